/* quamo-integrator-ablation — where does non-manifold integration (q + q̇ dt, renormalized)
 * differ from the exact exp map? Runs quamo-fixed with its tuned gains twice, changing only
 * the integrator, on constant spins of growing speed and on given clips, at several rates;
 * prints the output difference between the two and each one's error. */
#include "quamo/cli.h"
#include "quamo/protocol.h"
#include "quamo/quat.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PROG "quamo-integrator-ablation"

static const char s_about[] =
    "Runs quamo-fixed (committed tuned gains) with the exact exp-map integrator and with the\n"
    "non-manifold one (q + q'dt, renormalized), same gains, same input, and prints per case:\n"
    "the mean and max angle between the two outputs over all joints and frames (deg), and each\n"
    "one's MPJPE (mm). Cases: a pelvis spinning about the vertical at 2, 6, 12 and 20 rad/s\n"
    "(5 s, clean input, then 0.3 s of dropped frames every second so the filter coasts), and\n"
    "each CLIP (e.g. the DeepMimic spin and flip clips) with the noise preset.";

static double s_clip_diff(const quamo_clip *a, const quamo_clip *b, double *max_deg)
{
    double s = 0, mx = 0;
    long n = 0;
    for (int t = 0; t < a->frames; t++)
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
            double d = quamo_quat_angle_between(a->poses[t].rot[j], b->poses[t].rot[j]) * 180 / M_PI;
            s += d;
            mx = fmax(mx, d);
            n++;
        }
    *max_deg = mx;
    return n ? s / (double)n : 0;
}

/* One output kept per clip of a run (the output hook). */
static int s_keep(void *user, int c, int pass, const quamo_clip *out)
{
    (void)pass;
    quamo_clip **kept = user;
    return out && (kept[c] = quamo_clip_copy(out)) ? 0 : -1;
}

/* quamo-fixed with the exact and the non-manifold integrator on every input of in; one table
 * row per clip (labels[c]). */
static void s_run_cases(const char *const *labels, double rate, const quamo_clip_set *set,
                      const quamo_input_set *in)
{
    quamo_fixed_params par[2];
    quamo_fixed_params_init(&par[0], "quamo-fixed", NULL);
    par[1] = par[0];
    par[1].cfg.integrator = QUAMO_INTEGRATE_EULER;
    quamo_clip **out[2] = {calloc((size_t)set->n, sizeof(quamo_clip *)), calloc((size_t)set->n, sizeof(quamo_clip *))};
    quamo_metrics *pc[2] = {calloc((size_t)set->n, sizeof(quamo_metrics)), calloc((size_t)set->n, sizeof(quamo_metrics))};
    for (int v = 0; v < 2 && out[v] && pc[v]; v++) {
        quamo_protocol_hooks h = {.user = out[v], .output = s_keep, .per_clip = pc[v]};
        quamo_protocol_result r;
        if (quamo_protocol_run(set, in, quamo_method_find("quamo-fixed"), &par[v], &h, &r) != QUAMO_OK)
            fprintf(stderr, "quamo-integrator-ablation: %s\n", quamo_last_error());
    }
    for (int c = 0; c < set->n; c++) {
        if (!out[0] || !out[1] || !pc[0] || !pc[1] || !out[0][c] || !out[1][c])
            continue;
        quamo_metrics_result ra, rb;
        quamo_metrics_finish(&pc[0][c], &ra);
        quamo_metrics_finish(&pc[1][c], &rb);
        double mx, mean = s_clip_diff(out[0][c], out[1][c], &mx);
        printf("| %s | %g | %.4f | %.3f | %.2f | %.2f |\n", labels[c], rate, mean, mx, ra.mpjpe_mm, rb.mpjpe_mm);
    }
    for (int v = 0; v < 2; v++) {
        for (int c = 0; out[v] && c < set->n; c++)
            quamo_clip_destroy(&out[v][c]);
        free(out[v]);
        free(pc[v]);
    }
}

/* The spins of growing speed about the vertical, 5 s each: clean, then with 0.3 s drops. */
static void s_run_spins(double rate)
{
    static const double speeds[4] = {2, 6, 12, 20};
    char text[8][64];
    const char *labels[8];
    quamo_clip_set set;
    quamo_input_set in;
    quamo_clip_set_init(&set, rate);
    if (quamo_input_set_alloc(&in, 8, 1) != QUAMO_OK)
        return;
    for (int s = 0; s < 4; s++)
        for (int drops = 0; drops < 2; drops++) {
            quamo_clip *gt = quamo_clip_new((int)(5 * rate), rate);
            double y[3] = {0, 1, 0};
            for (int t = 0; gt && t < gt->frames; t++)
                quamo_quat_from_axis_angle(y, speeds[s] * gt->time_s[t], gt->poses[t].rot[0]);
            quamo_clip *x = gt ? quamo_clip_copy(gt) : NULL;
            for (int t = 0; drops && x && t < x->frames; t++)
                x->present[t] = fmod(x->time_s[t], 1.0) < 0.7;
            int c = set.n;
            if (!x || quamo_clip_set_add(&set, gt, 0) != QUAMO_OK) {
                quamo_clip_destroy(&x);
                continue;
            }
            in.in[c] = x;
            snprintf(text[c], sizeof text[c], "spin %g rad/s, %s", speeds[s], drops ? "0.3 s drops" : "clean");
            labels[c] = text[c];
        }
    in.clips = set.n;
    s_run_cases(labels, rate, &set, &in);
    quamo_input_set_free(&in);
    quamo_clip_set_free(&set);
}

/* The given clips with the noise preset (quamo/protocol.h's seed policy, base 1) or clean. */
static int s_run_clips(char *const *paths, int n, double rate, const char *noise)
{
    quamo_clip_set set;
    quamo_input_set in = {0};
    quamo_noise_params p;
    quamo_clip_set_init(&set, rate);
    int rc = 0;
    for (int c = 0; c < n && rc == 0; c++)
        if (quamo_clip_set_load(&set, paths[c], 0) != QUAMO_OK) {
            fprintf(stderr, "quamo-integrator-ablation: %s\n", quamo_last_error());
            rc = 1;
        }
    if (rc == 0 && strcmp(noise, "none") && !quamo_noise_preset(noise, &p))
        rc = quamo_input_set_noise(&in, &set, &p, 1, 1) != QUAMO_OK;
    else if (rc == 0 && (rc = quamo_input_set_alloc(&in, set.n, 1) != QUAMO_OK) == 0)
        for (int c = 0; c < set.n; c++)
            rc |= !(in.in[c] = quamo_clip_copy(set.gt[c]));
    char text[256][200];
    const char *labels[256];
    for (int c = 0; rc == 0 && c < set.n && c < 256; c++) {
        snprintf(text[c], sizeof text[c], "%s, %s", set.gt[c]->name, noise);
        labels[c] = text[c];
    }
    if (rc == 0 && set.n <= 256)
        s_run_cases(labels, rate, &set, &in);
    quamo_input_set_free(&in);
    quamo_clip_set_free(&set);
    return rc;
}

int main(int argc, char **argv)
{
    double rates[8] = {15, 25, 60};
    int nrates = 3;
    const char *noise = "hmr2", *rates_arg = NULL;
    const char *clips[256];
    int first_clip = argc, n_clips = 0;
    quamo_cli_opt opts[] = {
        QUAMO_CLI_POSITIONAL("CLIP", clips, &n_clips, 0, "clips to run besides the spin cases"),
        QUAMO_CLI_OPT_STRING("--rates", &rates_arg, "R1,R2,...",
                             "frame rates in 5..1000 Hz (at most 8)", .def = "15,25,60"),
        QUAMO_CLI_OPT_STRING("--noise", &noise, "NAME",
                             "noise preset of the CLIPs: hmr2, trace or none"),
        QUAMO_CLI_END,
    };
    const quamo_cli_spec spec = {
        .prog = PROG,
        .usage = "[--rates 15,25,60] [--noise hmr2|trace|none] [CLIP ...]",
        .about = s_about,
        .opts = opts,
    };
    int cli_rc;
    if (!quamo_cli_parse(&spec, argc, argv, &cli_rc)) return cli_rc;
    if (rates_arg) {
        nrates = 0;
        char buf[256];
        snprintf(buf, sizeof buf, "%s", rates_arg);
        for (char *tok = strtok(buf, ","); tok; tok = strtok(NULL, ","))
            if (nrates == 8 || quamo_cli_number(tok, 5, 1000, &rates[nrates++]))
                return quamo_cli_bad_value(PROG, "--rates", rates_arg,
                                           "at most 8 comma-separated rates in [5, 1000] Hz");
        if (nrates == 0)
            return quamo_cli_bad_value(PROG, "--rates", rates_arg, "comma-separated rates in Hz");
    }
    quamo_noise_params p;
    if (strcmp(noise, "none") && quamo_noise_preset(noise, &p))
        return quamo_cli_bad_value(PROG, "--noise", noise, "hmr2, trace or none");
    for (int k = 0; k < n_clips; k++)
        argv[argc - n_clips + k] = (char *)clips[k];
    first_clip = argc - n_clips;
    printf("| case | rate Hz | mean diff (deg) | max diff (deg) | MPJPE exact | MPJPE non-manifold |\n");
    printf("|---|---:|---:|---:|---:|---:|\n");
    for (int r = 0; r < nrates; r++) {
        s_run_spins(rates[r]);
        if (s_run_clips(argv + first_clip, argc - first_clip, rates[r], noise) != 0)
            return 1;
    }
    return 0;
}
