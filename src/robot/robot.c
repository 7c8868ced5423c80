/* Robot kinematics: forward kinematics of every link, geometric Jacobians, chains, lookups,
 * the --robot name resolution and the robot <-> SMPL frame change. The URDF reader is urdf.c. */
#include "quamo/robot.h"

#include <string.h>

#include "quamo/quat.h"

int quamo_robot_dof(const quamo_robot *robot)
{
    return robot->n_dof;
}

int quamo_robot_links(const quamo_robot *robot)
{
    return robot->n_links;
}

const char *quamo_robot_dof_name(const quamo_robot *robot, int dof)
{
    if (dof < 0 || dof >= robot->n_dof)
        return NULL;
    return robot->links[robot->dof_link[dof]].joint;
}

const quamo_robot_limits *quamo_robot_dof_limits(const quamo_robot *robot, int dof)
{
    if (dof < 0 || dof >= robot->n_dof)
        return NULL;
    return &robot->limits[dof];
}

const char *quamo_robot_link_name(const quamo_robot *robot, int link)
{
    if (link < 0 || link >= robot->n_links)
        return NULL;
    return robot->links[link].name;
}

int quamo_robot_dof_index(const quamo_robot *robot, const char *joint_name)
{
    for (int i = 0; i < robot->n_dof; i++)
        if (strcmp(robot->links[robot->dof_link[i]].joint, joint_name) == 0)
            return i;
    return -1;
}

int quamo_robot_link_index(const quamo_robot *robot, const char *name)
{
    for (int i = 0; i < robot->n_links; i++)
        if (strcmp(robot->links[i].name, name) == 0)
            return i;
    return -1;
}

/* The joint's motion in its own frame for position value: a rotation about the axis, or a
 * translation along it. */
static void s_joint_motion(const quamo_robot_link *l, double value, double pos[3], double rot[4])
{
    pos[0] = pos[1] = pos[2] = 0.0;
    quamo_quat_identity(rot);
    if (l->type == QUAMO_ROBOT_REVOLUTE || l->type == QUAMO_ROBOT_CONTINUOUS) {
        quamo_quat_from_axis_angle(l->axis, value, rot);
    } else if (l->type == QUAMO_ROBOT_PRISMATIC) {
        for (int k = 0; k < 3; k++)
            pos[k] = l->axis[k] * value;
    }
}

void quamo_robot_fk(const quamo_robot *robot, const double *q, quamo_robot_frames *out)
{
    for (int i = 0; i < robot->n_links; i++) {
        const quamo_robot_link *l = &robot->links[i];
        if (l->parent < 0) {
            out->pos[i][0] = out->pos[i][1] = out->pos[i][2] = 0.0;
            quamo_quat_identity(out->rot[i]);
        } else {
            /* T_i = T_parent * T_origin * T_motion(q) */
            const int p = l->parent;
            double d[3], local_rot[4], mpos[3], mrot[4], t[3];
            quamo_quat_rotate(out->rot[p], l->origin_pos, d);
            quamo_quat_mul(out->rot[p], l->origin_rot, local_rot);
            s_joint_motion(l, l->dof >= 0 ? q[l->dof] : 0.0, mpos, mrot);
            quamo_quat_rotate(local_rot, mpos, t);
            for (int k = 0; k < 3; k++)
                out->pos[i][k] = out->pos[p][k] + d[k] + t[k];
            quamo_quat_mul(local_rot, mrot, out->rot[i]);
            quamo_quat_normalize(out->rot[i], out->rot[i]);
        }
        quamo_quat_to_mat3(out->rot[i], out->mat[i]);
    }
    for (int i = robot->n_links; i < QUAMO_ROBOT_MAX_LINKS; i++) {
        memset(out->pos[i], 0, sizeof out->pos[i]);
        quamo_quat_identity(out->rot[i]);
        quamo_quat_to_mat3(out->rot[i], out->mat[i]);
    }
}

void quamo_robot_jacobian(const quamo_robot *robot, const quamo_robot_frames *frames, int link,
                          const double point[3], double *J)
{
    const int n = robot->n_dof;
    memset(J, 0, sizeof(double) * 6 * (size_t)n);
    if (link < 0 || link >= robot->n_links)
        return;
    const double *p = point ? point : frames->pos[link];
    for (int i = link; i >= 0; i = robot->links[i].parent) {
        const quamo_robot_link *l = &robot->links[i];
        if (l->dof < 0)
            continue;
        const double *m = frames->mat[i], *o = frames->pos[i];
        double a[3];
        for (int r = 0; r < 3; r++)
            a[r] = m[r * 3] * l->axis[0] + m[r * 3 + 1] * l->axis[1] + m[r * 3 + 2] * l->axis[2];
        const int c = l->dof;
        if (l->type == QUAMO_ROBOT_PRISMATIC) {
            for (int r = 0; r < 3; r++)
                J[r * n + c] = a[r];
        } else {
            const double d[3] = {p[0] - o[0], p[1] - o[1], p[2] - o[2]};
            J[0 * n + c] = a[1] * d[2] - a[2] * d[1];
            J[1 * n + c] = a[2] * d[0] - a[0] * d[2];
            J[2 * n + c] = a[0] * d[1] - a[1] * d[0];
            for (int r = 0; r < 3; r++)
                J[(3 + r) * n + c] = a[r];
        }
    }
}

int quamo_robot_chain(const quamo_robot *robot, int link, int *dofs, int max)
{
    if (link < 0 || link >= robot->n_links)
        return -1;
    int count = 0;
    for (int i = link; i >= 0; i = robot->links[i].parent)
        count += robot->links[i].dof >= 0;
    if (count > max)
        return -1;
    int k = count;
    for (int i = link; i >= 0; i = robot->links[i].parent)
        if (robot->links[i].dof >= 0)
            dofs[--k] = robot->links[i].dof;
    return count;
}

quamo_err quamo_robot_resolve(const char *name_or_path, const char *data_dir, char *path,
                              size_t n)
{
    static const struct {
        const char *name, *file;
    } known[] = {
        {"g1", "robots/unitree_g1/g1_29dof_rev_1_0.urdf"},
        {"h1", "robots/unitree_h1/h1.urdf"},
    };
    const size_t len = strlen(name_or_path);
    int w = -1;
    if (len >= 5 && strcmp(name_or_path + len - 5, ".urdf") == 0) {
        w = snprintf(path, n, "%s", name_or_path);
    } else {
        const char *dir = data_dir && data_dir[0] ? data_dir : quamo_default_data_dir();
        for (size_t i = 0; i < QUAMO_ARRAY_LEN(known); i++)
            if (strcmp(name_or_path, known[i].name) == 0)
                w = snprintf(path, n, "%s/%s", dir, known[i].file);
        if (w < 0)
            return quamo_fail(QUAMO_ERR_NOT_FOUND,
                              "--robot: unknown robot '%s': expected g1, h1 or FILE.urdf",
                              name_or_path);
    }
    if (w < 0 || (size_t)w >= n)
        return quamo_fail(QUAMO_ERR_TOO_BIG, "--robot: the path for '%s' is longer than %zu bytes",
                          name_or_path, n ? n - 1 : 0);
    return QUAMO_OK;
}

void quamo_robot_to_smpl_point(const double p[3], double dest[3])
{
    const double x = p[0], y = p[1], z = p[2];
    dest[0] = y;
    dest[1] = z;
    dest[2] = x;
}

void quamo_robot_from_smpl_point(const double p[3], double dest[3])
{
    const double x = p[0], y = p[1], z = p[2];
    dest[0] = z;
    dest[1] = x;
    dest[2] = y;
}

void quamo_robot_to_smpl_quat(const double q[4], double dest[4])
{
    dest[0] = q[0];
    quamo_robot_to_smpl_point(q + 1, dest + 1);
}

void quamo_robot_from_smpl_quat(const double q[4], double dest[4])
{
    dest[0] = q[0];
    quamo_robot_from_smpl_point(q + 1, dest + 1);
}
