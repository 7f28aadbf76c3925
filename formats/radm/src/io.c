/* io.c: file wrappers around the in-memory parser and writer: mmap, read,
 * and the atomic write every radm output goes through (temporary file in the
 * same folder, fsync, rename, fsync of the folder), so a crash or a full disk
 * never leaves a half-written file under the final name. */
#include "radm/container.h"
#include "alloc.h"

#include <errno.h>
#include <fcntl.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

/* A new temporary file beside path, PATH.tmp-XXXXXX, created exclusively
 * with mode 0666 so that the user's umask applies as to any file they
 * create (mkstemp's 0600, then a forced 0644, overrode it). The six
 * characters come from the process, the clock and a counter; a name that
 * exists is tried again. Returns the descriptor (tmp holds the name), or
 * -1 with errno. */
static int create_temp(char *tmp, size_t n)
{
    static const char digits[] = "abcdefghijklmnopqrstuvwxyz0123456789";
    static unsigned counter;
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    uint64_t x = ((uint64_t)getpid() << 32) ^ (uint64_t)ts.tv_nsec ^ ((uint64_t)ts.tv_sec << 20) ^ (uintptr_t)tmp;
    for (int attempt = 0; attempt < 100; attempt++) {
        x += 0x9e3779b97f4a7c15ull * (uint64_t)(__atomic_add_fetch(&counter, 1u, __ATOMIC_RELAXED));
        uint64_t z = x;
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        z ^= z >> 31;
        memcpy(tmp + n, ".tmp-", 5);
        for (int k = 0; k < 6; k++) tmp[n + 5 + k] = digits[(z >> (6 * k)) % 36u];
        tmp[n + 11] = 0;
        int fd = open(tmp, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
        if (fd >= 0 || errno != EEXIST) return fd;
    }
    errno = EEXIST;
    return -1;
}

static radm_result io_error(radm_error *err, const char *path, const char *what, int e)
{
    radm_result code = (e == ENOSPC || e == EDQUOT || e == ENOMEM) ? RADM_ERROR_TOO_LARGE : RADM_ERROR_IO;
    return radm_error_set(err, code, path, what, UINT64_MAX, "%s", strerror(e));
}

static radm_result open_sized(const char *path, int *fd_out, size_t *size_out, radm_error *err)
{
    int fd = open(path, O_RDONLY);
    if (fd < 0) return io_error(err, path, "open", errno);
    struct stat st;
    if (fstat(fd, &st) != 0) {
        int e = errno;
        close(fd);
        return io_error(err, path, "stat", e);
    }
    if (!S_ISREG(st.st_mode)) {
        close(fd);
        return radm_error_set(err, RADM_ERROR_IO, path, "open", UINT64_MAX, "not a regular file");
    }
    if ((uint64_t)st.st_size > (uint64_t)SIZE_MAX) {
        close(fd);
        return radm_error_set(err, RADM_ERROR_TOO_LARGE, path, "open", UINT64_MAX,
                              "%llu bytes do not fit this process's address space", (unsigned long long)st.st_size);
    }
    *fd_out = fd;
    *size_out = (size_t)st.st_size;
    return RADM_OK;
}

radm_result radm_file_map(const char *path, radm_file_bytes *out, radm_error *err)
{
    memset(out, 0, sizeof *out);
    int fd = -1;
    size_t size = 0;
    radm_result r = open_sized(path, &fd, &size, err);
    if (r != RADM_OK) return r;
    if (size == 0) {
        close(fd);
        out->mapped = 1;
        return RADM_OK;
    }
    void *p = mmap(NULL, size, PROT_READ, MAP_PRIVATE, fd, 0);
    int e = errno;
    close(fd);
    if (p == MAP_FAILED) return io_error(err, path, "mmap", e);
    out->data = p;
    out->size = size;
    out->mapped = 1;
    return RADM_OK;
}

radm_result radm_file_read(const char *path, radm_file_bytes *out, radm_error *err)
{
    return radm_file_read_with(path, NULL, out, err);
}

radm_result radm_file_read_with(const char *path, const radm_allocator *allocator, radm_file_bytes *out,
                                radm_error *err)
{
    memset(out, 0, sizeof *out);
    if (!radm_c_allocator_ok_(allocator))
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, path, "allocator", UINT64_MAX,
                              "give both alloc and release, or neither");
    const radm_allocator al = allocator ? *allocator : (radm_allocator){0};
    int fd = -1;
    size_t size = 0;
    radm_result r = open_sized(path, &fd, &size, err);
    if (r != RADM_OK) return r;
    uint8_t *buf = radm_c_alloc_(&al, size);
    if (!buf) {
        close(fd);
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, path, "read", UINT64_MAX, "no memory for %zu bytes", size);
    }
    size_t got = 0;
    while (got < size) {
        ssize_t n = read(fd, buf + got, size - got);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            int e = n < 0 ? errno : EIO;
            radm_c_release_(&al, buf);
            close(fd);
            return io_error(err, path, "read", e);
        }
        got += (size_t)n;
    }
    close(fd);
    out->data = buf;
    out->size = size;
    out->mapped = 0;
    out->allocator = al;
    return RADM_OK;
}

radm_result radm_file_load(const char *path, radm_file_bytes *bytes, radm_asset *asset, radm_error *err)
{
    return radm_file_load_with(path, NULL, 1, bytes, asset, err);
}

radm_result radm_file_load_with(const char *path, const radm_allocator *allocator, int map, radm_file_bytes *bytes,
                                radm_asset *asset, radm_error *err)
{
    radm_result r = map ? radm_file_map(path, bytes, err) : radm_file_read_with(path, allocator, bytes, err);
    if (r != RADM_OK) return r;
    r = radm_parse_with(bytes->data, bytes->size, allocator, asset, err);
    if (r != RADM_OK) {
        radm_file_release(bytes);
        if (err) { /* the parser knows the section and offset, not the name */
            size_t n = path ? strlen(path) : 0;
            if (n >= sizeof err->file) n = sizeof err->file - 1;
            if (n) memcpy(err->file, path, n);
            err->file[n] = 0;
        }
    }
    return r;
}

void radm_file_unmap(radm_file_bytes *bytes) { radm_file_release(bytes); }

void radm_file_release(radm_file_bytes *bytes)
{
    if (!bytes) return;
    if (bytes->data) {
        if (bytes->mapped)
            munmap((void *)bytes->data, bytes->size);
        else
            radm_c_release_(&bytes->allocator, (void *)bytes->data);
    }
    memset(bytes, 0, sizeof *bytes);
}

radm_result radm_write_file_atomic(const char *path, const void *bytes, size_t size, radm_error *err)
{
    return radm_write_file_atomic_with(path, NULL, bytes, size, err);
}

radm_result radm_write_file_atomic_with(const char *path, const radm_allocator *allocator, const void *bytes,
                                        size_t size, radm_error *err)
{
    if (!path || (!bytes && size))
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, path, "write", UINT64_MAX, "no path or no data");
    if (!radm_c_allocator_ok_(allocator))
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, path, "allocator", UINT64_MAX,
                              "give both alloc and release, or neither");
    size_t n = strlen(path);
    char *tmp = radm_c_alloc_(allocator, n + 16);
    if (!tmp) return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, path, "write", UINT64_MAX, "no memory");
    memcpy(tmp, path, n);
    int fd = create_temp(tmp, n);
    if (fd < 0) {
        radm_result r = io_error(err, path, "create temporary file", errno);
        radm_c_release_(allocator, tmp);
        return r;
    }
    const uint8_t *p = bytes;
    size_t done = 0;
    int e = 0;
    while (done < size) {
        ssize_t w = write(fd, p + done, size - done);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) {
            e = w < 0 ? errno : EIO;
            break;
        }
        done += (size_t)w;
    }
    if (!e && fsync(fd) != 0) e = errno;
    if (close(fd) != 0 && !e) e = errno;
    if (!e && rename(tmp, path) != 0) e = errno;
    if (e) {
        unlink(tmp);
        radm_c_release_(allocator, tmp);
        return io_error(err, path, "write", e);
    }
    radm_c_release_(allocator, tmp);
    /* Make the rename itself durable: fsync the folder (best effort: some
     * file systems refuse fsync on a directory, and the data is already safe). */
    char *dir = strdup(path);
    if (dir) {
        char *slash = strrchr(dir, '/');
        const char *d = ".";
        if (slash) {
            if (slash == dir)
                slash[1] = '\0';
            else
                *slash = '\0';
            d = dir;
        }
        int dfd = open(d, O_RDONLY);
        if (dfd >= 0) {
            (void)fsync(dfd);
            close(dfd);
        }
        free(dir);
    }
    return RADM_OK;
}
