/* quamo-integrator-ablation — where does non-manifold integration (q + q̇ dt, renormalized)
 * differ from the exact exp map? Runs quamo-fixed with its tuned gains twice, changing only
 * the integrator, on constant spins of growing speed and on given clips, at several rates;
 * prints the output difference between the two and each one's error. */
#include "quamo/cli.h"
#include "quamo/evaluate.h"
#include "quamo/methods.h"
#include "quamo/metrics.h"
#include "quamo/noise.h"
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

static double clip_diff(const quamo_clip *a, const quamo_clip *b, double *max_deg)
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

static double mpjpe(const quamo_clip *gt, const quamo_clip *o)
{
    quamo_metrics m;
    quamo_metrics_result r;
    quamo_metrics_reset(&m);
    quamo_metrics_add_clip(&m, gt, o, NULL);
    quamo_metrics_finish(&m, &r);
    return r.mpjpe_mm;
}

static void run_case(const char *label, double rate, const quamo_clip *gt, const quamo_clip *in)
{
    quamo_fixed_params exact, euler;
    quamo_fixed_params_init(&exact, "quamo-fixed", NULL);
    euler = exact;
    euler.cfg.integrator = QUAMO_INTEGRATE_EULER;
    const quamo_method *m = quamo_method_find("quamo-fixed");
    quamo_clip *a = quamo_method_run(m, &exact, in, NULL), *b = quamo_method_run(m, &euler, in, NULL);
    if (!a || !b) {
        fprintf(stderr, "quamo-integrator-ablation: %s: %s\n", label, quamo_last_error());
        quamo_clip_destroy(&a);
        quamo_clip_destroy(&b);
        return;
    }
    double mx, mean = clip_diff(a, b, &mx);
    printf("| %s | %g | %.4f | %.3f | %.2f | %.2f |\n", label, rate, mean, mx, mpjpe(gt, a), mpjpe(gt, b));
    quamo_clip_destroy(&a);
    quamo_clip_destroy(&b);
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
        const double speeds[4] = {2, 6, 12, 20};
        for (int s = 0; s < 4; s++) {
            quamo_clip *gt = quamo_clip_new((int)(5 * rates[r]), rates[r]);
            double y[3] = {0, 1, 0};
            for (int t = 0; t < gt->frames; t++)
                quamo_quat_from_axis_angle(y, speeds[s] * gt->time_s[t], gt->poses[t].rot[0]);
            quamo_clip *in = quamo_clip_copy(gt);
            char label[64];
            snprintf(label, sizeof label, "spin %g rad/s, clean", speeds[s]);
            run_case(label, rates[r], gt, in);
            for (int t = 0; t < in->frames; t++)
                in->present[t] = fmod(in->time_s[t], 1.0) < 0.7;
            snprintf(label, sizeof label, "spin %g rad/s, 0.3 s drops", speeds[s]);
            run_case(label, rates[r], gt, in);
            quamo_clip_destroy(&in);
            quamo_clip_destroy(&gt);
        }
        for (int c = first_clip; c < argc; c++) {
            quamo_clip *gt = quamo_eval_load_clip(argv[c], rates[r]);
            if (!gt) {
                fprintf(stderr, "quamo-integrator-ablation: %s: %s\n", argv[c], quamo_last_error());
                return 1;
            }
            quamo_noise_params p;
            quamo_clip *in = strcmp(noise, "none") && !quamo_noise_preset(noise, &p) ? quamo_noise_clip(gt, &p, 1, NULL)
                                                                                   : quamo_clip_copy(gt);
            char label[200];
            snprintf(label, sizeof label, "%s, %s", gt->name, noise);
            run_case(label, rates[r], gt, in);
            quamo_clip_destroy(&in);
            quamo_clip_destroy(&gt);
        }
    }
    return 0;
}
