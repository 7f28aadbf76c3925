/* radm_gl_table.h: the one way the project loads OpenGL entry points (the GL
 * runtime and `radm view`): an X-macro list of X(PFN type, name) entries
 * becomes a struct with one pointer per entry and a loader that fetches each
 * "gl" name through a get_proc callback of radm_gl_get_proc's shape. Needs
 * <GL/glcorearb.h> first. Private to the build, never installed. */
#ifndef RADM_GL_TABLE_H
#define RADM_GL_TABLE_H

#include <stddef.h>

#define RADM_GL_TABLE_FIELD(type, name) type name;

/* Object pointer to function pointer through a union: the conversion POSIX
 * dlsym relies on, which ISO C leaves undefined for a cast. */
#define RADM_GL_TABLE_LOAD(type, name)       \
    {                                        \
        union {                              \
            void *ptr;                       \
            type fn;                         \
        } u_;                                \
        u_.ptr = get_proc(user, "gl" #name); \
        if (!u_.ptr) return "gl" #name;      \
        t->name = u_.fn;                     \
    }

/* typedef struct NAME { ... } NAME; and
 * static const char *NAME##_load(NAME *t, get_proc, user): fills every
 * pointer and returns NULL, or returns the name of the first one missing. */
#define RADM_GL_TABLE(NAME, LIST)                                                                               \
    typedef struct NAME {                                                                                       \
        LIST(RADM_GL_TABLE_FIELD)                                                                               \
    } NAME;                                                                                                     \
    static inline const char *NAME##_load(NAME *t, void *(*get_proc)(void *user, const char *name), void *user) \
    {                                                                                                           \
        LIST(RADM_GL_TABLE_LOAD)                                                                                \
        return NULL;                                                                                            \
    }

#endif
