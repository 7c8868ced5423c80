/* fuzz_robot_map.c — libFuzzer target: the mapping-file parser (quamo_robot_map_parse) on any
 * bytes, and the solver on every map it accepts. An input is URDF FUZZ_SEP YAML; without the
 * separator (or when the URDF part is refused) the YAML is checked against the toy robot of
 * tests/robot_toy.h. An accepted map must keep the header's promises (indices in range, 1-3
 * joints per chain, weights >= 0, scales > 0, home inside the limits); the solver built on it
 * must give finite joint angles inside the limits for a few poses drawn from the input. */
#include "fuzz_util.h"
#include "../robot_toy.h"

#include "quamo/quat.h"
#include "quamo/robot_solver.h"

#include <math.h>

static quamo_robot s_robot;
static quamo_robot_map s_map;

static void s_check_map(const quamo_robot *r, const quamo_robot_map *m)
{
    if (m->dof != r->n_dof || m->n_chains < 0 || m->n_chains > QUAMO_ROBOT_MAP_MAX_CHAINS ||
        m->n_bodies < 0 || m->n_bodies > QUAMO_ROBOT_MAP_MAX_BODIES || !(m->root_scale > 0))
        abort();
    for (int c = 0; c < m->n_chains; c++) {
        const quamo_robot_map_chain *ch = &m->chains[c];
        if (ch->n < 1 || ch->n > QUAMO_ROBOT_MAP_CHAIN_DOF || ch->smpl < 1 ||
            ch->smpl >= QUAMO_SMPL_JOINTS || ch->from < 0 || ch->from >= ch->smpl)
            abort();
        for (int k = 0; k < ch->n; k++)
            if (ch->dofs[k] < 0 || ch->dofs[k] >= r->n_dof || !isfinite(ch->rest_rad[k])) abort();
    }
    for (int b = 0; b < m->n_bodies; b++) {
        const quamo_robot_map_body *bd = &m->bodies[b];
        if (bd->link <= 0 || bd->link >= r->n_links || bd->smpl < 0 ||
            bd->smpl >= QUAMO_SMPL_JOINTS || !(bd->position_weight >= 0) ||
            !(bd->orientation_weight >= 0) || !(bd->scale > 0) || bd->anchor_link < 0 ||
            bd->anchor_link >= r->n_links)
            abort();
    }
    for (int d = 0; d < r->n_dof; d++)
        if (!(m->home[d] >= r->limits[d].lower && m->home[d] <= r->limits[d].upper)) abort();
}

static void s_solve(const uint8_t *data, size_t size)
{
    quamo_robot_solver *s = quamo_robot_solver_new(&s_robot, &s_map, NULL);
    if (!s) abort(); /* an accepted map always makes a solver */
    quamo_pose pose;
    quamo_robot_solution sol;
    quamo_pose_rest(&pose);
    for (int f = 0; f < 4; f++) {
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
            double v[3];
            for (int k = 0; k < 3; k++) {
                size_t i = (size_t)(f * 97 + j * 3 + k);
                v[k] = size ? (data[i % size] - 127.5) / 40.0 : 0.0;
            }
            quamo_quat_from_rotvec(v, pose.rot[j]);
        }
        if (quamo_robot_solver_step(s, &pose, 0.01, &sol) != QUAMO_OK) abort();
        for (int d = 0; d < sol.dof; d++)
            if (!isfinite(sol.q[d]) || sol.q[d] < s_robot.limits[d].lower ||
                sol.q[d] > s_robot.limits[d].upper)
                abort();
    }
    quamo_robot_solver_destroy(&s);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const uint8_t *urdf, *yaml;
    size_t nu, ny;
    fuzz_split(data, size, &urdf, &nu, &yaml, &ny);
    /* the URDF part is parsed again only when it changed (most mutations touch the YAML) */
    static uint8_t last[1 << 16];
    static size_t n_last = (size_t)-1;
    if (nu != n_last || nu > sizeof last || memcmp(last, urdf, nu)) {
        if (nu == 0 || quamo_robot_parse(&s_robot, (const char *)urdf, nu, "fuzz.urdf") != QUAMO_OK)
            if (quamo_robot_parse(&s_robot, toy_urdf, sizeof toy_urdf - 1, "toy.urdf") != QUAMO_OK)
                abort();
        n_last = nu <= sizeof last ? nu : (size_t)-1;
        if (nu <= sizeof last) memcpy(last, urdf, nu);
    }
    if (quamo_robot_map_parse(&s_map, &s_robot, (const char *)yaml, ny, "fuzz.yaml") != QUAMO_OK) {
        if (fuzz_has_control(quamo_last_error())) abort(); /* one printable line */
        return 0;
    }
    s_check_map(&s_robot, &s_map);
    s_solve(yaml, ny);
    return 0;
}
