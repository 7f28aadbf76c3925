/* radm/export.h: RADM_API marks the functions the installed libraries
 * (libradm_container, libradm_runtime, libradm_runtime_gl) export. They are
 * built with hidden visibility, so everything else (the helpers the
 * libraries' own files share) stays inside; tests/install checks that each
 * library's dynamic symbols are exactly the RADM_API declarations of the
 * installed headers. */
#ifndef RADM_EXPORT_H
#define RADM_EXPORT_H

#if defined(_WIN32) || defined(__CYGWIN__)
#if defined(RADM_BUILDING_LIBRARY)
#define RADM_API __declspec(dllexport)
#elif defined(RADM_SHARED)
#define RADM_API __declspec(dllimport)
#else
#define RADM_API
#endif
#elif defined(__GNUC__) || defined(__clang__)
#define RADM_API __attribute__((visibility("default")))
#else
#define RADM_API
#endif

#endif
