/* The learned-QuaMo rows of the method registry (quamo/methods.h): "quamo", "quamo-noaccel",
 * "quamo-nobias", all driven by one loaded model. */
#include "learn/learn_internal.h"

#include "quamo/methods.h"

#include <stdio.h>
#include <string.h>

/* The registered rows share one model and one batch-1 runner for the process:
 * quamo_method_run drives one method at a time (the registry itself is process-wide). Kept
 * until exit, like the registry. */
static quamo_learn_model *s_model;
static quamo_learn_runner *s_runner;
static quamo_learn_method_params s_variant[3];

static int s_reset(void *state, const void *params)
{
    (void)params;
    quamo_learn_track_reset(state);
    return 0;
}

static int s_step(void *state, const quamo_pose *ref, double dt_s, const void *params,
                  quamo_pose *out)
{
    const quamo_learn_method_params *p = params;
    quamo_learn_track *t = state;
    if (!p || !p->runner)
        return quamo_fail(QUAMO_ERR_INVALID, "quamo: no model (quamo_learn_method_params)");
    /* the driver passes dt_s = 0 on a track's first frame, which the track ignores */
    if (t->frames > 0 && !(dt_s > 0.0))
        return quamo_fail(QUAMO_ERR_INVALID, "quamo: dt_s = %g after the first frame", dt_s);
    if (quamo_learn_track_step(p->runner, t, ref, dt_s > 0.0 ? dt_s : 1.0, &p->cfg, out) != 0)
        return quamo_fail(QUAMO_ERR_INVALID, "quamo: step failed: %s", quamo_last_error());
    return 0;
}

/* A dropped frame shows the state's constant-velocity coast, as the fixed-gain methods do
 * and as training saw it (rollout.h); before the track has a state it holds. */
static int s_predict(const void *state, double dt_s, const void *params, quamo_pose *out)
{
    (void)params;
    const quamo_learn_track *t = state;
    if (quamo_learn_track_coast(t, dt_s, out) != 0) *out = t->ref0; /* frame 0's output */
    return 0;
}

static const quamo_method s_method = {
    .name = "quamo",
    .description = "QuaMo with learned gains per frame (ControlNet + InitNet, docs/learn.md)",
    .state_size = sizeof(quamo_learn_track),
    .reset = s_reset,
    .step = s_step,
    .predict = s_predict,
};

const quamo_method *quamo_learn_method(void)
{
    return &s_method;
}

int quamo_learn_register_methods(const char *weights_path)
{
    if (s_model) return quamo_fail(QUAMO_ERR_INVALID, "learned methods already registered");
    quamo_learn_model *m =
        weights_path ? quamo_learn_model_load(weights_path) : quamo_learn_model_load_default();
    if (!m) return -1;
    quamo_learn_runner *r = quamo_learn_runner_new(m, 1);
    if (!r) {
        quamo_learn_model_destroy(&m);
        return -1;
    }
    s_model = m;
    s_runner = r;
    static const char *const names[3] = {"quamo", "quamo-noaccel", "quamo-nobias"};
    static const char *const desc[3] = {
        "QuaMo with learned gains per frame (ControlNet + InitNet, docs/learn.md)",
        "learned QuaMo, ablation: no reference-acceleration term",
        "learned QuaMo, ablation: no bias term"};
    for (int i = 0; i < 3; i++) {
        s_variant[i].runner = r;
        quamo_filter_config_default(&s_variant[i].cfg);
        s_variant[i].cfg.use_accel = i != 1;
        s_variant[i].cfg.use_bias = i != 2;
        quamo_method mm = s_method;
        snprintf(mm.name, sizeof mm.name, "%s", names[i]);
        mm.description = desc[i];
        mm.params = &s_variant[i];
        if (quamo_method_register(&mm) != 0) return -1;
    }
    return 0;
}
