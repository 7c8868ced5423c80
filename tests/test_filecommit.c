/* test_filecommit.c — quamo/filecommit.h: a finished write replaces the file and leaves no
 * temp; an abort or a failed write keeps the old content; a device is written in place; the
 * temporary is new (O_EXCL: a stale one is left alone, a planted link is not followed); a
 * link to a regular file is refused; bad paths are refused with a message naming them. */
#include "check.h"

#include "quamo/filecommit.h"

#include <dirent.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static char s_dir[256];

/* s_dir/name in a static buffer: copy it before the next call */
static const char *s_path(const char *name)
{
    static char buf[512];
    snprintf(buf, sizeof buf, "%s/%s", s_dir, name);
    return buf;
}

/* number of entries of s_dir whose name starts with prefix */
static int s_count(const char *prefix)
{
    DIR *d = opendir(s_dir);
    int n = 0;
    for (struct dirent *e; d && (e = readdir(d));)
        n += !strncmp(e->d_name, prefix, strlen(prefix));
    if (d) closedir(d);
    return n;
}

static int s_read(const char *path, char *buf, size_t n)
{
    FILE *f = fopen(path, "r");
    if (!f) return -1;
    size_t got = fread(buf, 1, n - 1, f);
    buf[got] = '\0';
    fclose(f);
    return (int)got;
}

static int s_write(const char *path, const char *text, int finish)
{
    quamo_filecommit fc;
    FILE *f = quamo_filecommit_open(&fc, path, "w");
    if (!f) return -1;
    fputs(text, f);
    if (!finish) {
        quamo_filecommit_abort(&fc);
        return 1;
    }
    return quamo_filecommit_finish(&fc) == QUAMO_OK ? 0 : -1;
}

int main(void)
{
    check_temp_dir("filecommit", s_dir, sizeof s_dir);
    char buf[256];
    char out[512], tmp[600], target[512], link[512];
    snprintf(out, sizeof out, "%s", s_path("out.txt"));
    snprintf(tmp, sizeof tmp, "%s.tmp.%ld.0", out, (long)getpid());

    CHECK(s_write(out, "first\n", 1) == 0, "write: %s", quamo_last_error());
    CHECK(s_read(out, buf, sizeof buf) == 6 && !strcmp(buf, "first\n"), "content '%s'", buf);
    CHECK(s_count("out.txt.tmp") == 0, "no temp left after finish");

    /* while writing, the old file stays whole; abort keeps it */
    quamo_filecommit fc;
    FILE *f = quamo_filecommit_open(&fc, out, "w");
    CHECK(f && !strcmp(fc.write_path, tmp) && !fc.in_place, "writes %s", fc.write_path);
    if (f) fputs("second\n", f), fflush(f);
    CHECK(s_read(out, buf, sizeof buf) == 6 && !strcmp(buf, "first\n"), "old file while writing");
    quamo_filecommit_abort(&fc);
    CHECK(s_read(out, buf, sizeof buf) == 6 && !strcmp(buf, "first\n"), "abort keeps the old file");
    CHECK(s_count("out.txt.tmp") == 0, "no temp left after abort");

    CHECK(s_write(out, "second\n", 1) == 0 && s_read(out, buf, sizeof buf) == 7, "replace");

    /* a stale temporary (a crash) and a planted link at the first name are left alone: the
     * next free name is used, nothing is written through the link */
    char victim[512], planted[600];
    snprintf(victim, sizeof victim, "%s", s_path("victim.txt"));
    snprintf(planted, sizeof planted, "%s.tmp.%ld.1", out, (long)getpid());
    FILE *stale = fopen(tmp, "w");
    CHECK(stale && fputs("stale\n", stale) >= 0 && fclose(stale) == 0, "make a stale temp");
    CHECK(s_write(victim, "victim\n", 1) == 0 && symlink(victim, planted) == 0, "plant a link");
    f = quamo_filecommit_open(&fc, out, "w");
    char third[600];
    snprintf(third, sizeof third, "%s.tmp.%ld.2", out, (long)getpid());
    CHECK(f && !strcmp(fc.write_path, third), "a new name past the stale file and the link: %s",
          f ? fc.write_path : quamo_last_error());
    if (f) fputs("third\n", f);
    CHECK(f && quamo_filecommit_finish(&fc) == QUAMO_OK, "finish past stale temps");
    CHECK(s_read(out, buf, sizeof buf) == 6 && !strcmp(buf, "third\n"), "replaced: '%s'", buf);
    CHECK(s_read(victim, buf, sizeof buf) == 7 && !strcmp(buf, "victim\n"),
          "the link's target untouched: '%s'", buf);
    CHECK(s_read(tmp, buf, sizeof buf) == 6, "the stale temp left as it was");
    unlink(tmp);
    unlink(planted);

    /* begin creates the temporary with the mode asked (& ~umask) and keeps it open */
    mode_t old_mask = umask(022);
    CHECK(quamo_filecommit_begin(&fc, out, 0640) == QUAMO_OK && fc.fd >= 0, "begin: %s",
          quamo_last_error());
    struct stat st;
    CHECK(lstat(fc.write_path, &st) == 0 && S_ISREG(st.st_mode) && (st.st_mode & 0777) == 0640,
          "temporary created 0640: %o", (unsigned)(st.st_mode & 0777));
    CHECK(quamo_filecommit_finish(&fc) == QUAMO_OK && stat(out, &st) == 0 && st.st_size == 0 &&
              (st.st_mode & 0777) == 0640,
          "finished: empty, 0640");
    umask(old_mask);

    /* a device is written in place, never renamed over */
    CHECK(s_write("/dev/null", "x\n", 1) == 0, "/dev/null: %s", quamo_last_error());
    CHECK(stat("/dev/null", &st) == 0 && S_ISCHR(st.st_mode), "/dev/null is still a device");
    CHECK(access("/dev/null.tmp", F_OK) != 0, "no /dev/null.tmp");
    /* so is a link to a device, and /dev/stdout whatever it leads to */
    snprintf(link, sizeof link, "%s", s_path("null.txt"));
    CHECK(symlink("/dev/null", link) == 0 && s_write(link, "x\n", 1) == 0, "link to /dev/null: %s",
          quamo_last_error());
    CHECK(lstat(link, &st) == 0 && S_ISLNK(st.st_mode), "the link to a device stays a link");
    CHECK(quamo_path_write_in_place("/dev/stdout"), "/dev/stdout is written in place");
    unlink(link);

    /* a link to a regular file is refused: nothing written through it, the link kept */
    snprintf(target, sizeof target, "%s", s_path("target.txt"));
    snprintf(link, sizeof link, "%s", s_path("link.txt"));
    CHECK(s_write(target, "t\n", 1) == 0 && symlink(target, link) == 0, "make link");
    CHECK(s_write(link, "through\n", 1) == -1 && strstr(quamo_last_error(), "is a symbolic link"),
          "write to a link refused: '%s'", quamo_last_error());
    CHECK(lstat(link, &st) == 0 && S_ISLNK(st.st_mode), "link stays a link");
    CHECK(s_read(target, buf, sizeof buf) == 2, "target not written through the link: '%s'", buf);
    CHECK(s_count("link.txt.tmp") == 0, "no temp left by the refusal");

    /* failures name the path; nothing is left behind */
    CHECK(s_write(s_path("no/such/dir.txt"), "x", 1) == -1 &&
              strstr(quamo_last_error(), "no/such/dir.txt.tmp.") &&
              strstr(quamo_last_error(), ": cannot create"),
          "missing folder: '%s'", quamo_last_error());
    char sub[512];
    snprintf(sub, sizeof sub, "%s", s_path("sub"));
    f = quamo_filecommit_open(&fc, sub, "w"); /* sub does not exist yet: sub.tmp.<pid>.0 */
    CHECK(f && mkdir(sub, 0700) == 0 && mkdir(s_path("sub/x"), 0700) == 0, "make dirs");
    if (f) fputs("x", f);
    CHECK(f && quamo_filecommit_finish(&fc) == QUAMO_ERR_IO &&
              strstr(quamo_last_error(), "sub: write failed"),
          "rename over a non-empty folder fails: '%s'", quamo_last_error());
    CHECK(s_count("sub.tmp") == 0, "failed finish removes the temp");
    CHECK(s_write(sub, "x", 1) == -1 && strstr(quamo_last_error(), "cannot create"),
          "a folder is refused: '%s'", quamo_last_error());
    /* a stream error (a full device, written in place) fails the finish */
    f = quamo_filecommit_open(&fc, "/dev/full", "w");
    if (f) {
        setvbuf(f, NULL, _IONBF, 0);
        fputs("x", f);
        CHECK(quamo_filecommit_finish(&fc) == QUAMO_ERR_IO, "/dev/full: write error reported");
    }
    char longp[QUAMO_FILECOMMIT_PATH_MAX + 8];
    memset(longp, 'a', sizeof longp - 1);
    longp[sizeof longp - 1] = '\0';
    CHECK(quamo_filecommit_begin(&fc, longp, 0) == QUAMO_ERR_INVALID, "too long a path refused");
    CHECK(quamo_filecommit_begin(&fc, "", 0) == QUAMO_ERR_INVALID, "empty path refused");
    quamo_filecommit_abort(&fc); /* safe after a failed begin */

    check_remove_tree(s_dir);
    return check_report();
}
