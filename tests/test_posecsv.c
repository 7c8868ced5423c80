/* Pose CSV: round trip, dropped rows and irregular times, errors with line and column;
 * quamo_clip_resample to 25/30/60 Hz. */
#include "check.h"
#include "mocap_synth.h"
#include "quamo/clip.h"
#include "quamo/evaluate.h"
#include "quamo/mocap.h"
#include "quamo/posecsv.h"
#include "quamo/quat.h"

#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

static quamo_clip *s_spin_clip(int frames, double rate, double w_rad_s)
{
    quamo_clip *c = quamo_clip_new(frames, rate);
    for (int i = 0; i < frames; i++) {
        double t = i / rate;
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
            double v[3] = {w_rad_s * t * (j % 3 == 0), w_rad_s * t * (j % 3 == 1),
                           0.5 * w_rad_s * t * (j % 3 == 2)};
            quamo_quat_from_rotvec(v, c->poses[i].rot[j]);
        }
        c->poses[i].root[0] = 0.5 * t;
        c->poses[i].root[1] = 0.9;
        c->poses[i].root[2] = -0.25 * t;
    }
    snprintf(c->name, sizeof c->name, "spin");
    return c;
}

static void test_round_trip(void)
{
    quamo_clip *c = s_spin_clip(50, 30.0, 2.0);
    c->present[7] = 0; /* a dropped frame is not written */
    const char *p = synth_path("rt.csv");
    CHECK(quamo_posecsv_write(c, p) == QUAMO_OK, "%s", quamo_last_error());
    CHECK(access(synth_path("rt.csv.tmp"), F_OK) != 0, "temp file left behind");
    quamo_clip *r = quamo_mocap_load(p);
    CHECK(r != NULL, "%s", quamo_last_error());
    if (r) {
        CHECK(r->frames == 49, "frames %d", r->frames);
        CHECK_NEAR(r->rate_hz, 30.0, 1e-6);
        CHECK(!strcmp(r->name, "rt"), "name %s", r->name);
        double m = 0;
        for (int i = 0, k = 0; i < c->frames; i++) {
            if (!c->present[i]) continue;
            CHECK_NEAR(r->time_s[k], c->time_s[i], 1e-8); /* %.9g: 9 significant digits */
            for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
                for (int q = 0; q < 4; q++) {
                    double d = fabs(r->poses[k].rot[j][q] - c->poses[i].rot[j][q]);
                    if (d > m) m = d;
                }
            for (int q = 0; q < 3; q++) CHECK_NEAR(r->poses[k].root[q], c->poses[i].root[q], 1e-8);
            k++;
        }
        printf("round trip: max quaternion component error %.2g (%%.9g)\n", m);
        CHECK(m < 1e-8, "round trip error %g", m);
        /* the gap shows in the times */
        CHECK_NEAR(r->time_s[7] - r->time_s[6], 2.0 / 30.0, 1e-9);
    }
    quamo_clip_destroy(&r);
    quamo_clip_destroy(&c);
}

static char *s_header(char *buf)
{
    char *w = buf + sprintf(buf, "time_s,root_x,root_y,root_z");
    for (int j = 0; j < 24; j++) w += sprintf(w, ",j%d_w,j%d_x,j%d_y,j%d_z", j, j, j, j);
    *w++ = '\n';
    *w = 0;
    return w;
}

static char *s_row(char *w, double t)
{
    w += sprintf(w, "%g,0,0.9,0", t);
    for (int j = 0; j < 24; j++) w += sprintf(w, ",1,0,0,0");
    *w++ = '\n';
    *w = 0;
    return w;
}

static void s_bad(const char *file, const char *text, const char *expect)
{
    quamo_clip *c = quamo_posecsv_read(synth_write(file, text));
    CHECK(c == NULL, "%s accepted", file);
    CHECK(strstr(quamo_last_error(), expect) != NULL, "%s: '%s' lacks '%s'", file,
          quamo_last_error(), expect);
    printf("  %-14s -> %s\n", file, quamo_last_error());
    quamo_clip_destroy(&c);
}

/* A device (also behind a link, like /dev/stdout) is written in place, never renamed over:
 * `quamo-convert in.bvh /dev/stdout` as root used to replace /dev/stdout with a regular file.
 * A link to a regular file is refused (no output is written through a link): the link and its
 * target stay as they were. */
static void test_write_through_symlink(void)
{
    quamo_clip *c = s_spin_clip(20, 30.0, 1.0);
    const char *target = synth_path("target.csv"), *link = synth_path("link.csv");
    const char *dev = synth_path("null.csv");
    FILE *f = fopen(target, "w");
    CHECK(f != NULL, "create %s", target);
    if (f) fclose(f);
    CHECK(symlink(target, link) == 0, "symlink %s", link);
    CHECK(quamo_posecsv_write(c, link) != QUAMO_OK &&
              strstr(quamo_last_error(), "is a symbolic link"),
          "a link to a file refused: %s", quamo_last_error());
    struct stat st;
    CHECK(lstat(link, &st) == 0 && S_ISLNK(st.st_mode), "the symlink was replaced by a file");
    CHECK(stat(target, &st) == 0 && st.st_size == 0, "the target was written through the link");
    CHECK(symlink("/dev/null", dev) == 0, "symlink %s", dev);
    CHECK(quamo_posecsv_write(c, dev) == QUAMO_OK, "a link to /dev/null: %s", quamo_last_error());
    CHECK(lstat(dev, &st) == 0 && S_ISLNK(st.st_mode), "the link to a device was replaced");
    CHECK(stat("/dev/null", &st) == 0 && S_ISCHR(st.st_mode), "/dev/null is still a device");
    quamo_clip_destroy(&c);
}

/* A clip with a value that is not finite is refused by the writer (nothing written): the
 * converter wrote "inf" into the CSV and exited 0. */
static void test_write_refuses_nonfinite(void)
{
    quamo_clip *c = s_spin_clip(5, 30.0, 1.0);
    const char *p = synth_path("inf.csv");
    c->poses[3].root[1] = INFINITY;
    quamo_err e = quamo_posecsv_write(c, p);
    CHECK(e == QUAMO_ERR_INVALID && strstr(quamo_last_error(), "inf.csv: frame 3: root_y is inf"),
          "%d %s", e, quamo_last_error());
    CHECK(access(p, F_OK) != 0 && access(synth_path("inf.csv.tmp"), F_OK) != 0,
          "a file was written");
    c->poses[3].root[1] = 0;
    c->poses[2].rot[5][2] = NAN;
    CHECK(quamo_posecsv_write(c, p) == QUAMO_ERR_INVALID &&
              strstr(quamo_last_error(), "frame 2: j5_y is"),
          "%s", quamo_last_error());
    c->present[2] = 0; /* absent frames are not written: their values do not matter */
    CHECK(quamo_posecsv_write(c, p) == QUAMO_OK, "%s", quamo_last_error());
    quamo_clip_destroy(&c);
}

static void test_irregular_and_errors(void)
{
    static char buf[1 << 16], t[1 << 16];
    char *w = s_header(buf);
    const double times[] = {0.0, 0.04, 0.08, 0.2, 0.21, 0.21, 0.3};
    for (int i = 0; i < 7; i++) w = s_row(w, times[i]);
    quamo_clip *c = quamo_posecsv_read(synth_write("irregular.csv", buf));
    CHECK(c && c->frames == 7, "%s", quamo_last_error());
    if (c) {
        CHECK_NEAR(c->time_s[3], 0.2, 0);
        CHECK(c->rate_hz > 0, "rate %g", c->rate_hz);
    }
    quamo_clip_destroy(&c);
    /* bad header: column 6 misspelt */
    snprintf(t, sizeof t, "%s", buf);
    memcpy(strstr(t, "j0_x"), "j0_q", 4);
    s_bad("header.csv", t, "header.csv:1:6");
    /* decreasing time on line 4 */
    w = s_header(t);
    w = s_row(w, 0.0);
    w = s_row(w, 0.5);
    w = s_row(w, 0.25);
    s_bad("backwards.csv", t, "backwards.csv:4:1");
    /* a non-number in line 2, column 3 */
    w = s_header(t);
    s_row(w, 0.0);
    char *f = strchr(strchr(strchr(w, ',') + 1, ','), ',') - 3; /* root_y value */
    f = strchr(w, ',') + 1;
    f = strchr(f, ',') + 1;
    f[0] = 'x';
    s_bad("nonnum.csv", t, "nonnum.csv:2:3");
    /* too few fields */
    w = s_header(t);
    sprintf(w, "0,1,2\n");
    s_bad("short.csv", t, "short.csv:2:4");
    /* non-unit quaternion */
    w = s_header(t);
    w += sprintf(w, "0,0,0,0,2,0,0,0");
    for (int j = 1; j < 24; j++) w += sprintf(w, ",1,0,0,0");
    sprintf(w, "\n");
    s_bad("norm.csv", t, "norm.csv:2:5");
    /* an absurd nominal rate: rows 1e-300 s apart */
    w = s_header(t);
    w = s_row(w, 0.0);
    w = s_row(w, 1e-300);
    s_bad("tiny_step.csv", t, "tiny_step.csv: median time step 1e-300 s (1e+300 Hz): expected a "
                              "frame rate of 0.1..10000 Hz");
    s_bad("empty.csv", "", "empty");
    s_header(t);
    s_bad("noheader_rows.csv", t, "no rows");
}

/* A header field or a value holding a terminal escape, or 1000 bytes long (synth_hostile). */
static void s_hostile(const char *file, const char *tmpl, const char *expect)
{
    synth_hostile(file, tmpl, expect, quamo_posecsv_read);
}

static void test_hostile_fields(void)
{
    static char t[1 << 14];
    s_header(t);
    char *f = strstr(t, "root_x");
    memmove(f + 1, f + 6, strlen(f + 6) + 1);
    f[0] = '@';
    s_hostile("hostile_header.csv", t,
              "hostile_header.csv:1:2: header: expected column 'root_x', found '@' (the header is "
              "time_s,root_x,");
    char *w = s_header(t);
    s_row(w, 0.0);
    f = strchr(strchr(w, ',') + 1, ',') + 1; /* root_y */
    memmove(f + 1, f + 3, strlen(f + 3) + 1);
    f[0] = '@';
    s_hostile("hostile_value.csv", t,
              "hostile_value.csv:2:3: root_y: expected a finite number, found '@'");
}

static int s_load_csv(const char *path)
{
    quamo_clear_error();
    quamo_clip *c = quamo_posecsv_read(path);
    int silent = !c && !quamo_last_error()[0];
    quamo_clip_destroy(&c);
    return silent;
}

static void test_fuzz(void)
{
    static char buf[1 << 16];
    char *w = s_header(buf);
    for (int i = 0; i < 5; i++) w = s_row(w, 0.04 * i);
    CHECK(synth_fuzz("fuzz.csv", buf, 300, 9, s_load_csv) == 0, "silent refusal");
}

static void test_resample(void)
{
    /* 120 Hz, constant angular velocity: slerp at any time reproduces the analytic rotation */
    quamo_clip *c = s_spin_clip(241, 120.0, 3.0); /* 2 s */
    const double rates[] = {25, 30, 60};
    for (int k = 0; k < 3; k++) {
        quamo_clip *r = quamo_clip_resample(c, rates[k]);
        CHECK(r != NULL, "%s", quamo_last_error());
        if (!r) continue;
        CHECK(r->frames == (int)(2.0 * rates[k]) + 1, "%g Hz: %d frames", rates[k], r->frames);
        double m = 0;
        for (int i = 0; i < r->frames; i++) {
            double t = r->time_s[i];
            CHECK_NEAR(t, i / rates[k], 1e-12);
            for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
                double v[3] = {3.0 * t * (j % 3 == 0), 3.0 * t * (j % 3 == 1),
                               1.5 * t * (j % 3 == 2)}, q[4];
                quamo_quat_from_rotvec(v, q);
                double a = quamo_quat_angle_between(q, r->poses[i].rot[j]);
                if (a > m) m = a;
            }
            CHECK_NEAR(r->poses[i].root[0], 0.5 * t, 1e-12);
        }
        printf("resample 120 -> %g Hz: %d frames, max rotation error %.2g rad\n", rates[k],
               r->frames, m);
        CHECK(m < 1e-6, "slerp error %g", m); /* quat.c slerp switches to nlerp for close quaternions */
        quamo_clip_destroy(&r);
    }
    /* dropped frames are skipped as samples */
    c->present[100] = 0;
    quamo_clip *r = quamo_clip_resample(c, 25);
    CHECK(r && r->frames == 51, "with a gap");
    quamo_clip_destroy(&r);
    CHECK(quamo_clip_resample(c, 0) == NULL, "rate 0 accepted");
    quamo_clip_destroy(&c);
}

/* The 3 KB file of the bound report: three rows, then a 100 000 s gap. Resampled to 25 Hz it
 * used to become 2.5 M frames (gigabytes); now refused before any allocation, naming the file
 * and the span. Run in a child under a 1 GiB address-space limit so that a build without the
 * cap fails quickly (out of memory, a message without the span) instead of swapping. */
static void test_clip_caps(void)
{
    static char text[8192];
    char *w = s_header(text);
    w = s_row(w, 0.0);
    w = s_row(w, 0.04);
    w = s_row(w, 0.08);
    s_row(w, 100000.0);
    const char *path = synth_write("gap.csv", text);
    CHECK(strlen(text) < 4096, "the reproducer is about 3 KB (%zu bytes)", strlen(text));
    pid_t pid = fork();
    if (pid == 0) {
#if !defined(__SANITIZE_ADDRESS__) && !defined(QUAMO_SANITIZE)
        struct rlimit lim = {1u << 30, 1u << 30};
        setrlimit(RLIMIT_AS, &lim);
#endif
        quamo_clip *c = quamo_eval_load_clip(path, 25.0, NULL);
        const char *e = quamo_last_error();
        int ok = c == NULL && strstr(e, "gap.csv") && strstr(e, "100000") && strstr(e, "3600");
        if (!ok) fprintf(stderr, "gap.csv: %s -> '%s'\n", c ? "accepted" : "refused", e);
        else printf("  gap.csv -> %s\n", e), fflush(stdout);
        _exit(ok ? 0 : 1);
    }
    int status = 0;
    CHECK(pid > 0 && check_wait_child(pid, 120, &status) && WIFEXITED(status) &&
              WEXITSTATUS(status) == 0,
          "a 100 000 s gap is refused with the file and the span (status %d)", status);

    /* the caps can be moved: 10 s of clip against 5 s and 20 s, and a frame cap */
    quamo_clip *c = s_spin_clip(301, 30.0, 1.0);
    snprintf(c->source, sizeof c->source, "ten.csv");
    quamo_clip_limits lim = quamo_clip_limits_default();
    lim.max_seconds = 5;
    CHECK(quamo_clip_resample_limited(c, 25, &lim) == NULL &&
              strstr(quamo_last_error(), "ten.csv") && strstr(quamo_last_error(), "cap of 5 s"),
          "10 s over a 5 s cap: '%s'", quamo_last_error());
    lim.max_seconds = 20;
    quamo_clip *r = quamo_clip_resample_limited(c, 25, &lim);
    CHECK(r && r->frames == 251, "10 s under a 20 s cap: %d frames", r ? r->frames : -1);
    quamo_clip_destroy(&r);
    lim.max_frames = 250;
    CHECK(quamo_clip_resample_limited(c, 25, &lim) == NULL &&
              strstr(quamo_last_error(), "251 frames"),
          "251 frames over a 250-frame cap: '%s'", quamo_last_error());
    /* a huge rate or time cannot overflow the frame count */
    CHECK(quamo_clip_resample(c, 1e300) == NULL && strstr(quamo_last_error(), "frames"),
          "1e300 Hz: '%s'", quamo_last_error());
    c->time_s[0] = -1e308;
    c->time_s[300] = 1e308;
    CHECK(quamo_clip_resample(c, 25) == NULL && strstr(quamo_last_error(), "spans inf"),
          "a span of inf: '%s'", quamo_last_error());
    quamo_clip_destroy(&c);
    /* a time step too small for a finite rate names the file */
    w = s_header(text);
    w = s_row(w, 0.0);
    s_row(w, 1e-320);
    s_bad("tiny_step.csv", text, "tiny_step.csv: median time step");
}

static void test_real_resample(void)
{
    const char *dir = check_data_dir_or_skip("mocap/cmu/asfamc");
    char p[1024];
    snprintf(p, sizeof p, "%s/mocap/cmu/asfamc/02_01.amc", dir);
    quamo_clip *c = quamo_mocap_load(p);
    CHECK(c != NULL, "%s", quamo_last_error());
    if (!c) return;
    quamo_clip *r = quamo_clip_resample(c, 25);
    CHECK(r && r->frames == (int)floor(342 / 120.0 * 25 + 1e-9) + 1, "02_01 at 25 Hz: %d",
          r ? r->frames : -1);
    const char *out = synth_path("02_01_25.csv");
    CHECK(r && quamo_posecsv_write(r, out) == QUAMO_OK, "%s", quamo_last_error());
    quamo_clip *back = quamo_mocap_load(out);
    CHECK(back && back->frames == r->frames && fabs(back->rate_hz - 25) < 1e-6, "re-read");
    quamo_clip_destroy(&back);
    quamo_clip_destroy(&r);
    quamo_clip_destroy(&c);
}

int main(void)
{
    test_round_trip();
    test_write_through_symlink();
    test_write_refuses_nonfinite();
    test_irregular_and_errors();
    test_hostile_fields();
    test_fuzz();
    test_resample();
    test_clip_caps();
    synth_cleanup();
    int rc = check_report();
    if (rc) return rc;
    test_real_resample();
    synth_cleanup();
    return check_report();
}
