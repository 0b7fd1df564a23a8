/* Replay driver of the fuzz targets without libFuzzer (built with gcc by
 * `make test`): runs LLVMFuzzerTestOneInput on every file named, or on every
 * file of every directory named. Exit 1 when a path cannot be read; an input
 * that breaks an invariant aborts. */
#include <dirent.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static int run_file(const char *path)
{
    FILE *f = fopen(path, "rb");
    long n;
    uint8_t *buf;
    if (f == NULL || fseek(f, 0, SEEK_END) != 0 || (n = ftell(f)) < 0 || fseek(f, 0, SEEK_SET) != 0) {
        fprintf(stderr, "replay: cannot read %s\n", path);
        if (f != NULL) {
            fclose(f);
        }
        return -1;
    }
    buf = malloc((size_t)n + 1u);
    if (buf == NULL || fread(buf, 1, (size_t)n, f) != (size_t)n) {
        fprintf(stderr, "replay: cannot read %s\n", path);
        fclose(f);
        free(buf);
        return -1;
    }
    fclose(f);
    if (getenv("REPLAY_VERBOSE") != NULL) {
        fprintf(stderr, "replay: %s (%ld bytes)\n", path, n);
    }
    (void)LLVMFuzzerTestOneInput(buf, (size_t)n);
    free(buf);
    return 0;
}

static int cmp(const void *a, const void *b) { return strcmp(*(char *const *)a, *(char *const *)b); }

int main(int argc, char **argv)
{
    int i, bad = 0;
    long files = 0;
    for (i = 1; i < argc; i++) {
        struct stat st;
        if (stat(argv[i], &st) != 0) {
            continue; /* a target without regression inputs has no directory */
        }
        if (S_ISDIR(st.st_mode)) {
            DIR *d = opendir(argv[i]);
            struct dirent *e;
            char **names = NULL;
            size_t nn = 0, k;
            if (d == NULL) {
                bad = 1;
                continue;
            }
            while ((e = readdir(d)) != NULL) {
                char **grown;
                if (e->d_name[0] == '.') {
                    continue;
                }
                grown = realloc(names, (nn + 1u) * sizeof *names);
                if (grown == NULL) {
                    return 2;
                }
                names = grown;
                names[nn] = malloc(strlen(argv[i]) + strlen(e->d_name) + 2u);
                if (names[nn] == NULL) {
                    return 2;
                }
                sprintf(names[nn], "%s/%s", argv[i], e->d_name);
                nn++;
            }
            closedir(d);
            if (nn > 0u) {
                qsort(names, nn, sizeof *names, cmp);
            }
            for (k = 0; k < nn; k++) {
                struct stat fs;
                if (stat(names[k], &fs) == 0 && S_ISREG(fs.st_mode)) {
                    bad |= run_file(names[k]) != 0;
                    files++;
                }
                free(names[k]);
            }
            free(names);
        } else {
            bad |= run_file(argv[i]) != 0;
            files++;
        }
    }
    printf("%ld inputs replayed\n", files);
    return bad;
}
