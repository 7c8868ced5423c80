/* AMP humanoid CSV: xyzw quaternions and Z-up, checked against the same motion in DeepMimic's
 * wxyz / Y-up JSON (backflip); real clips; corrupt input. */
#include "check.h"
#include "mocap_synth.h"
#include "quamo/mocap.h"
#include "quamo/quat.h"
#include "quamo/smpl.h"

#include <string.h>

static double s_mpjpe(const quamo_pose *a, const quamo_pose *b)
{
    double xa[QUAMO_SMPL_JOINTS][3], xb[QUAMO_SMPL_JOINTS][3], s = 0;
    quamo_smpl_fk(NULL, a, xa, NULL);
    quamo_smpl_fk(NULL, b, xb, NULL);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double d[3] = {xa[j][0] - xb[j][0], xa[j][1] - xb[j][1], xa[j][2] - xb[j][2]};
        s += sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    }
    return s / QUAMO_SMPL_JOINTS;
}

static char s_skel[1024];

static void s_bad(const char *file, const char *text, const char *expect)
{
    quamo_clip *c = quamo_ampcsv_load(synth_write(file, text), s_skel, NULL, NULL);
    CHECK(c == NULL, "%s accepted", file);
    CHECK(strstr(quamo_last_error(), expect) != NULL, "%s: '%s' lacks '%s'", file,
          quamo_last_error(), expect);
    printf("  %-12s -> %s\n", file, quamo_last_error());
    quamo_clip_destroy(&c);
}

int main(void)
{
    const char *dir = check_data_dir_or_skip("mocap/amp_cmu/csv");
    char p[1024], q[1024];
    snprintf(s_skel, sizeof s_skel, "%s/mocap/amp_cmu/csv/amp_humanoid_skeleton.json", dir);
    /* the pitfall pair: xyzw + Z-up (AMP) vs wxyz + Y-up (DeepMimic), same backflip */
    snprintf(p, sizeof p, "%s/mocap/amp_cmu/csv/amp_humanoid_backflip.csv", dir);
    snprintf(q, sizeof q, "%s/mocap/deepmimic/motions/humanoid3d_backflip.txt", dir);
    quamo_mocap_info info;
    quamo_clip *a = quamo_mocap_load_with(p, NULL, &info), *d = quamo_mocap_load(q);
    CHECK(a && d, "%s", quamo_last_error());
    if (a && d) {
        CHECK(!strcmp(info.format, "ampcsv") && info.up_axis == 2, "format %s up %d", info.format,
              info.up_axis);
        CHECK(a->frames == d->frames, "frames %d vs %d", a->frames, d->frames);
        double m = 0;
        for (int f = 0; f < a->frames && f < d->frames; f++) {
            double e = s_mpjpe(&a->poses[f], &d->poses[f]);
            if (e > m) m = e;
        }
        printf("AMP (xyzw, Z-up) vs DeepMimic (wxyz, Y-up) backflip: worst frame MPJPE %.3g mm\n",
               m * 1000);
        CHECK(m < 0.005, "AMP and DeepMimic backflips differ by %g m", m);
    }
    quamo_clip_destroy(&a);
    quamo_clip_destroy(&d);
    /* real clips */
    struct {
        const char *clip;
        int frames;
        double rate;
    } cases[] = {{"walk", 154, 60}, {"run", 82, 60}, {"dance", 902, 60}, {"hop", 297, 60},
                 {"cartwheel", 287, 60}, {"backflip", 29, 16}};
    printf("AMP CSV (clip, frames, rate, min foot y, residual):\n");
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        snprintf(p, sizeof p, "%s/mocap/amp_cmu/csv/amp_humanoid_%s.csv", dir, cases[i].clip);
        quamo_clip *c = quamo_mocap_load(p);
        CHECK(c != NULL, "%s", quamo_last_error());
        if (!c) continue;
        double minfoot = 1e9, rooty = 0;
        for (int f = 0; f < c->frames; f++) {
            double x[QUAMO_SMPL_JOINTS][3];
            quamo_smpl_fk(NULL, &c->poses[f], x, NULL);
            for (int j = QUAMO_LEFT_ANKLE; j <= QUAMO_RIGHT_FOOT; j++)
                if (j != QUAMO_SPINE3 && x[j][1] < minfoot) minfoot = x[j][1];
            rooty += c->poses[f].root[1] / c->frames;
        }
        printf("  %-22s %4d %5.1f Hz %+.3f m %.2f deg\n", c->name, c->frames, c->rate_hz, minfoot,
               c->residual_deg);
        CHECK(c->frames == cases[i].frames, "%s: %d frames", c->name, c->frames);
        CHECK_NEAR(c->rate_hz, cases[i].rate, 1e-9);
        CHECK(minfoot > -0.15 && minfoot < 0.1, "%s: feet at %g", c->name, minfoot);
        CHECK(quamo_clip_check(c, 1e-9) == 0, "%s", quamo_last_error());
        /* Z-up became Y-up: the walking pelvis is 0.7-1.1 m above the floor */
        if (!strcmp(cases[i].clip, "walk")) CHECK(rooty > 0.7 && rooty < 1.1, "root y %g", rooty);
        quamo_clip_destroy(&c);
    }
    /* corrupt */
    static char hdr[4096], t[8192];
    snprintf(p, sizeof p, "%s/mocap/amp_cmu/csv/amp_humanoid_walk.csv", dir);
    FILE *f = fopen(p, "r");
    char *l1 = fgets(hdr, sizeof hdr, f);
    size_t h1 = strlen(hdr);
    char *l2 = fgets(hdr + h1, (int)(sizeof hdr - h1), f);
    fclose(f);
    CHECK(l1 && l2, "read header");
    snprintf(t, sizeof t, "%s0,0,1", hdr);
    s_bad("short.csv", t, "short.csv:3: row has 3 fields, expected 63");
    snprintf(t, sizeof t, "%s", hdr);
    s_bad("norows.csv", t, "at least one row");
    snprintf(t, sizeof t, "# fps=60 quaternion order wxyz\n%s", hdr + h1);
    s_bad("wxyz.csv", t, "wxyz");
    snprintf(t, sizeof t, "%s", hdr);
    char *c = strstr(t, "torso_qx");
    memcpy(c, "torso_qw", 8);
    s_bad("swapped.csv", t, "torso_qx");
    char row[2048], *w = row;
    w += sprintf(w, "0,0,1");
    for (int b = 0; b < 15; b++) w += sprintf(w, ",0,0,0,%s", b == 3 ? "3" : "1");
    snprintf(t, sizeof t, "%s%s\n", hdr, row);
    s_bad("norm.csv", t, "right_upper_arm quaternion norm 3");
    synth_cleanup();
    return check_report();
}
