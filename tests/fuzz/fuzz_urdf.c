/* fuzz_urdf.c — libFuzzer target: the URDF reader (quamo_robot_parse) on any bytes. A model it
 * accepts must keep the header's promises (parents first, unit axes, ordered limits, dofs
 * mapped to links), and its forward kinematics and Jacobians at a fixed joint vector must be
 * finite, and a refusal's message must be one printable line; anything else aborts, which libFuzzer reports as a crash. */
#include "fuzz_util.h"
#include "quamo/robot.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static quamo_robot s_robot;
static quamo_robot_frames s_frames;

static void s_check_model(void)
{
    const quamo_robot *r = &s_robot;
    if (r->n_links < 1 || r->n_links > QUAMO_ROBOT_MAX_LINKS || r->n_dof < 0 ||
        r->n_dof > QUAMO_ROBOT_MAX_DOF || r->links[0].parent != -1)
        abort();
    for (int i = 1; i < r->n_links; i++) {
        const quamo_robot_link *l = &r->links[i];
        const double n = sqrt(l->axis[0] * l->axis[0] + l->axis[1] * l->axis[1] +
                              l->axis[2] * l->axis[2]);
        if (l->parent < 0 || l->parent >= i || fabs(n - 1.0) > 1e-12 ||
            (l->dof >= 0 && r->dof_link[l->dof] != i))
            abort();
    }
    for (int d = 0; d < r->n_dof; d++)
        if (!(r->limits[d].lower <= r->limits[d].upper) || !(r->limits[d].velocity > 0))
            abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (quamo_robot_parse(&s_robot, (const char *)data, size, "fuzz") != QUAMO_OK) {
        if (fuzz_has_control(quamo_last_error())) abort(); /* one printable line */
        return 0;
    }
    s_check_model();
    double q[QUAMO_ROBOT_MAX_DOF], J[6 * QUAMO_ROBOT_MAX_DOF];
    for (int d = 0; d < QUAMO_ROBOT_MAX_DOF; d++)
        q[d] = 0.1 * (d + 1);
    quamo_robot_fk(&s_robot, q, &s_frames);
    for (int i = 0; i < s_robot.n_links; i++) {
        quamo_robot_jacobian(&s_robot, &s_frames, i, NULL, J);
        for (int k = 0; k < 6 * s_robot.n_dof; k++)
            if (!isfinite(J[k]))
                abort();
        for (int k = 0; k < 3; k++)
            if (!isfinite(s_frames.pos[i][k]))
                abort();
    }
    int dofs[QUAMO_ROBOT_MAX_DOF];
    if (quamo_robot_chain(&s_robot, s_robot.n_links - 1, dofs, QUAMO_ROBOT_MAX_DOF) < 0)
        abort();
    return 0;
}
