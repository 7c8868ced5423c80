/* Robot models: URDF reading (G1 and H1 from the shared data, checked against the file text
 * read here independently; small URDF strings written here), forward kinematics against closed
 * forms, the rpy convention by hand, the geometric Jacobian against central finite differences
 * (h = 1e-6, |J - J_fd| <= 1e-7 on every entry, orientation rows through the log map), chains,
 * lookups, --robot resolution, the robot <-> SMPL frame change, and every refusal with its
 * message. */
#include "check.h"
#include "quote_check.h"
#include "quamo/quat.h"
#include "quamo/robot.h"

#include <string.h>

static quamo_robot s_robot; /* ~30 kB: not on the stack */
static quamo_robot_frames s_frames, s_fplus, s_fminus;

static quamo_err s_parse(const char *xml)
{
    return quamo_robot_parse(&s_robot, xml, strlen(xml), "t.urdf");
}

/* ---- closed-form FK ---- */

#define S_TWO_LINK                                                                             \
    "<robot name='two'>\n"                                                                     \
    "<link name='base'/><link name='l1'/><link name='l2'/><link name='tip'/>\n"                \
    "<joint name='j1' type='revolute'><parent link='base'/><child link='l1'/>"                 \
    "<axis xyz='0 0 1'/><limit lower='-3' upper='3' velocity='2' effort='10'/></joint>\n"      \
    "<joint name='j2' type='revolute'><origin xyz='0.7 0 0'/><parent link='l1'/>"              \
    "<child link='l2'/><axis xyz='0 0 2'/><limit lower='-2' upper='2.5' velocity='3' "         \
    "effort='5'/></joint>\n"                                                                   \
    "<joint name='tipj' type='fixed'><origin xyz='0.4 0 0'/><parent link='l2'/>"               \
    "<child link='tip'/></joint>\n"                                                            \
    "</robot>\n"

static void test_two_link(void)
{
    CHECK(s_parse(S_TWO_LINK) == QUAMO_OK, "%s", quamo_last_error());
    CHECK(quamo_robot_dof(&s_robot) == 2 && quamo_robot_links(&s_robot) == 4, "dof %d links %d",
          quamo_robot_dof(&s_robot), quamo_robot_links(&s_robot));
    CHECK(strcmp(s_robot.name, "two") == 0, "name %s", s_robot.name);
    CHECK(quamo_robot_dof_index(&s_robot, "j2") == 1, "j2");
    CHECK(quamo_robot_dof_index(&s_robot, "tipj") == -1, "a fixed joint has no dof");
    CHECK(quamo_robot_link_index(&s_robot, "tip") == 3, "tip");
    CHECK(quamo_robot_link_index(&s_robot, "nope") == -1, "unknown link");
    CHECK(strcmp(quamo_robot_dof_name(&s_robot, 0), "j1") == 0, "dof 0 name");
    CHECK(quamo_robot_dof_name(&s_robot, 2) == NULL, "out of range");
    const quamo_robot_limits *lim = quamo_robot_dof_limits(&s_robot, 1);
    CHECK(lim && lim->lower == -2 && lim->upper == 2.5 && lim->velocity == 3 && lim->effort == 5,
          "j2 limits");
    CHECK(s_robot.links[2].axis[2] == 1.0, "axis normalised: %g", s_robot.links[2].axis[2]);
    const double L1 = 0.7, L2 = 0.4;
    uint64_t rng = 0x9E3779B97F4A7C15ull;
    for (int trial = 0; trial < 20; trial++) {
        double q[2] = {6 * check_rng_uniform(&rng) - 3, 6 * check_rng_uniform(&rng) - 3};
        quamo_robot_fk(&s_robot, q, &s_frames);
        const double *p = s_frames.pos[3];
        CHECK_NEAR(p[0], L1 * cos(q[0]) + L2 * cos(q[0] + q[1]), 1e-14);
        CHECK_NEAR(p[1], L1 * sin(q[0]) + L2 * sin(q[0] + q[1]), 1e-14);
        CHECK_NEAR(p[2], 0.0, 1e-14);
        /* the tip's rotation is about z by q1 + q2 */
        double rv[3];
        quamo_quat_to_rotvec(s_frames.rot[3], rv);
        double a = remainder(q[0] + q[1], 2 * M_PI);
        CHECK_NEAR(rv[2], a, 1e-12);
        CHECK_NEAR(s_frames.mat[3][0], cos(q[0] + q[1]), 1e-14);
    }
    int dofs[4];
    CHECK(quamo_robot_chain(&s_robot, 3, dofs, 4) == 2 && dofs[0] == 0 && dofs[1] == 1, "chain");
    CHECK(quamo_robot_chain(&s_robot, 3, dofs, 1) == -1, "chain too long for max");
    CHECK(quamo_robot_chain(&s_robot, 0, dofs, 4) == 0, "root chain empty");
    CHECK(quamo_robot_chain(&s_robot, 9, dofs, 4) == -1, "bad link");
}

/* base -j1 (revolute z)-> l1 -j2 (revolute y, up a)-> l2 -j3 (prismatic x, forward b)-> l3:
 * p3 = Rz(q1) (cos q2 (b + q3), 0, a - sin q2 (b + q3)). Joints listed before their links. */
static const char s_three_link[] =
    "<?xml version='1.0'?>\n<robot name='three'>\n"
    "<joint name='j3' type='prismatic'><origin xyz='0.5 0 0'/><parent link='l2'/>"
    "<child link='l3'/><axis xyz='1 0 0'/><limit lower='-0.1' upper='0.3' velocity='1' "
    "effort='100'/></joint>\n"
    "<joint name='j1' type='continuous'><parent link='base'/><child link='l1'/>"
    "<axis xyz='0 0 1'/></joint>\n"
    "<joint name='j2' type='revolute'><origin xyz='0 0 0.3' rpy='0 0 0'/><parent link='l1'/>"
    "<child link='l2'/><axis xyz='0 1 0'/><limit lower='-1.5' upper='1.5' velocity='4' "
    "effort='20'/></joint>\n"
    "<link name='l3'><visual><geometry><mesh filename='package://absent.stl'/></geometry>"
    "</visual></link>\n"
    "<link name='base'><inertial><mass value='1'/></inertial></link><link name='l1'/>"
    "<link name='l2'/>\n</robot>\n";

static void test_three_link(void)
{
    CHECK(s_parse(s_three_link) == QUAMO_OK, "%s", quamo_last_error());
    CHECK(quamo_robot_dof(&s_robot) == 3, "dof %d", quamo_robot_dof(&s_robot));
    /* dofs in file order: j3, j1, j2; links parents first: base, l1, l2, l3 */
    int j1 = quamo_robot_dof_index(&s_robot, "j1"), j2 = quamo_robot_dof_index(&s_robot, "j2"),
        j3 = quamo_robot_dof_index(&s_robot, "j3");
    CHECK(j3 == 0 && j1 == 1 && j2 == 2, "dof order %d %d %d", j3, j1, j2);
    CHECK(strcmp(quamo_robot_link_name(&s_robot, 0), "base") == 0, "root first");
    for (int i = 1; i < quamo_robot_links(&s_robot); i++)
        CHECK(s_robot.links[i].parent < i, "parents first at %d", i);
    const quamo_robot_limits *c = quamo_robot_dof_limits(&s_robot, j1);
    CHECK(c->lower == -INFINITY && c->upper == INFINITY && c->velocity == INFINITY,
          "continuous without limit is unbounded");
    const double a = 0.3, b = 0.5;
    uint64_t rng = 12345;
    int l3 = quamo_robot_link_index(&s_robot, "l3");
    for (int trial = 0; trial < 20; trial++) {
        double q[3];
        q[j1] = 20 * check_rng_uniform(&rng) - 10;
        q[j2] = 3 * check_rng_uniform(&rng) - 1.5;
        q[j3] = 0.4 * check_rng_uniform(&rng) - 0.1;
        quamo_robot_fk(&s_robot, q, &s_frames);
        double r = b + q[j3], x = cos(q[j2]) * r, z = a - sin(q[j2]) * r;
        CHECK_NEAR(s_frames.pos[l3][0], x * cos(q[j1]), 1e-13);
        CHECK_NEAR(s_frames.pos[l3][1], x * sin(q[j1]), 1e-13);
        CHECK_NEAR(s_frames.pos[l3][2], z, 1e-13);
    }
    int dofs[3];
    CHECK(quamo_robot_chain(&s_robot, l3, dofs, 3) == 3 && dofs[0] == j1 && dofs[1] == j2 &&
              dofs[2] == j3, "chain root side first");
}

/* ---- rpy: R = Rz(y) Ry(p) Rx(r), by hand ---- */

static void s_mat_mul(const double a[9], const double b[9], double d[9])
{
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++)
            d[r * 3 + c] = a[r * 3] * b[c] + a[r * 3 + 1] * b[3 + c] + a[r * 3 + 2] * b[6 + c];
}

static void test_rpy(void)
{
    /* (pi/2, 0, pi/2): Rx(90) then Rz(90) about the fixed axes: x -> y, y -> z, z -> x. */
    const char *xml = "<robot name='r'><link name='a'/><link name='b'/>"
                      "<joint name='f' type='fixed'><origin xyz='1 2 3' rpy='1.5707963267948966 0 "
                      "1.5707963267948966'/><parent link='a'/><child link='b'/></joint></robot>";
    CHECK(s_parse(xml) == QUAMO_OK, "%s", quamo_last_error());
    quamo_robot_fk(&s_robot, NULL, &s_frames);
    const double want[9] = {0, 0, 1, 1, 0, 0, 0, 1, 0}; /* columns: images of x, y, z */
    for (int k = 0; k < 9; k++)
        CHECK_NEAR(s_frames.mat[1][k], want[k], 1e-15);
    CHECK(s_frames.pos[1][0] == 1 && s_frames.pos[1][1] == 2 && s_frames.pos[1][2] == 3, "xyz");

    /* a general case against the three matrices multiplied here */
    const double r = 0.3, p = -0.5, y = 1.1;
    const double rx[9] = {1, 0, 0, 0, cos(r), -sin(r), 0, sin(r), cos(r)};
    const double ry[9] = {cos(p), 0, sin(p), 0, 1, 0, -sin(p), 0, cos(p)};
    const double rz[9] = {cos(y), -sin(y), 0, sin(y), cos(y), 0, 0, 0, 1};
    double t[9], m[9];
    s_mat_mul(rz, ry, t);
    s_mat_mul(t, rx, m);
    xml = "<robot name='r'><link name='a'/><link name='b'/>"
          "<joint name='f' type='fixed'><origin rpy='0.3 -0.5 1.1'/><parent link='a'/>"
          "<child link='b'/></joint></robot>";
    CHECK(s_parse(xml) == QUAMO_OK, "%s", quamo_last_error());
    quamo_robot_fk(&s_robot, NULL, &s_frames);
    for (int k = 0; k < 9; k++)
        CHECK_NEAR(s_frames.mat[1][k], m[k], 1e-15);
}

/* ---- the Jacobian against central differences ---- */

/* A branched 3-D tree: rpy offsets everywhere, revolute, continuous, prismatic, fixed joints,
 * unnormalised axes. */
static const char s_tree[] =
    "<robot name='tree'>\n"
    "<link name='pelvis'/><link name='a1'/><link name='a2'/><link name='a3'/><link name='hand'/>"
    "<link name='b1'/><link name='b2'/><link name='foot'/>\n"
    "<joint name='ja1' type='revolute'><origin xyz='0.1 0.2 0.3' rpy='0.2 -0.4 0.9'/>"
    "<parent link='pelvis'/><child link='a1'/><axis xyz='0.3 -0.2 0.9'/>"
    "<limit lower='-3' upper='3' velocity='5' effort='9'/></joint>\n"
    "<joint name='ja2' type='continuous'><origin xyz='0 -0.25 0.05' rpy='1.2 0.1 -0.3'/>"
    "<parent link='a1'/><child link='a2'/><axis xyz='1 1 0'/></joint>\n"
    "<joint name='ja3' type='prismatic'><origin xyz='0.2 0 -0.1' rpy='0 0.7 0'/>"
    "<parent link='a2'/><child link='a3'/><axis xyz='0 0.6 0.8'/>"
    "<limit lower='-0.2' upper='0.2' velocity='1' effort='50'/></joint>\n"
    "<joint name='jh' type='fixed'><origin xyz='0.05 0.02 -0.3' rpy='0.5 0.5 0.5'/>"
    "<parent link='a3'/><child link='hand'/></joint>\n"
    "<joint name='jb1' type='revolute'><origin xyz='0 0.1 -0.2' rpy='-0.3 0 0.2'/>"
    "<parent link='pelvis'/><child link='b1'/><axis xyz='0 1 0'/>"
    "<limit lower='-2' upper='2' velocity='5' effort='9'/></joint>\n"
    "<joint name='jb2' type='revolute'><origin xyz='0 0 -0.4' rpy='0 0 1.0'/>"
    "<parent link='b1'/><child link='b2'/><axis xyz='1 0 0'/>"
    "<limit lower='-2' upper='2' velocity='5' effort='9'/></joint>\n"
    "<joint name='jf' type='fixed'><origin xyz='0.1 0 -0.4'/>"
    "<parent link='b2'/><child link='foot'/></joint>\n"
    "</robot>\n";

/* max |J - J_fd| over the 6 x dof entries for the point at `local` in link's frame. */
static double s_jacobian_error(const double *q0, int link, const double local[3])
{
    const int n = quamo_robot_dof(&s_robot);
    const double h = 1e-6;
    double J[6 * QUAMO_ROBOT_MAX_DOF], q[QUAMO_ROBOT_MAX_DOF], p[3];
    quamo_robot_fk(&s_robot, q0, &s_frames);
    quamo_quat_rotate(s_frames.rot[link], local, p);
    for (int k = 0; k < 3; k++)
        p[k] += s_frames.pos[link][k];
    quamo_robot_jacobian(&s_robot, &s_frames, link, p, J);
    double worst = 0.0;
    for (int c = 0; c < n; c++) {
        memcpy(q, q0, sizeof(double) * (size_t)n);
        q[c] = q0[c] + h;
        quamo_robot_fk(&s_robot, q, &s_fplus);
        q[c] = q0[c] - h;
        quamo_robot_fk(&s_robot, q, &s_fminus);
        double pp[3], pm[3], dq[4], cm[4], w[3];
        quamo_quat_rotate(s_fplus.rot[link], local, pp);
        quamo_quat_rotate(s_fminus.rot[link], local, pm);
        for (int k = 0; k < 3; k++) {
            double v = ((s_fplus.pos[link][k] + pp[k]) - (s_fminus.pos[link][k] + pm[k])) / (2 * h);
            worst = fmax(worst, fabs(J[k * n + c] - v));
        }
        /* world angular velocity: log(R+ R-^T) / 2h */
        quamo_quat_conj(s_fminus.rot[link], cm);
        quamo_quat_mul(s_fplus.rot[link], cm, dq);
        quamo_quat_to_rotvec(dq, w);
        for (int k = 0; k < 3; k++)
            worst = fmax(worst, fabs(J[(3 + k) * n + c] - w[k] / (2 * h)));
    }
    return worst;
}

static void s_check_jacobian(const char *what, uint64_t seed)
{
    const int n = quamo_robot_dof(&s_robot);
    uint64_t rng = seed;
    double worst = 0.0;
    for (int trial = 0; trial < 25; trial++) {
        double q[QUAMO_ROBOT_MAX_DOF];
        for (int c = 0; c < n; c++) {
            const quamo_robot_limits *l = quamo_robot_dof_limits(&s_robot, c);
            double lo = isfinite(l->lower) ? l->lower : -7, hi = isfinite(l->upper) ? l->upper : 7;
            q[c] = lo + (hi - lo) * check_rng_uniform(&rng);
        }
        for (int link = 0; link < quamo_robot_links(&s_robot); link++) {
            double local[3] = {check_rng_uniform(&rng) - 0.5, check_rng_uniform(&rng) - 0.5,
                               check_rng_uniform(&rng) - 0.5};
            worst = fmax(worst, s_jacobian_error(q, link, local));
        }
    }
    CHECK(worst <= 1e-7, "%s: max |J - J_fd| = %.3g > 1e-7", what, worst);
    printf("%s: max |J - J_fd| = %.2g (h = 1e-6, 25 random joint vectors x every link)\n", what,
           worst);
}

static void test_jacobian(void)
{
    CHECK(s_parse(s_tree) == QUAMO_OK, "%s", quamo_last_error());
    CHECK(quamo_robot_dof(&s_robot) == 5, "dof %d", quamo_robot_dof(&s_robot));
    s_check_jacobian("tree", 0x9E3779B97F4A7C15ull);
    /* columns off the chain are zero; NULL point = the link's origin */
    double q[5] = {0.3, -0.2, 0.1, 0.4, -0.5}, J[30], J2[30];
    quamo_robot_fk(&s_robot, q, &s_frames);
    int foot = quamo_robot_link_index(&s_robot, "foot");
    quamo_robot_jacobian(&s_robot, &s_frames, foot, NULL, J);
    quamo_robot_jacobian(&s_robot, &s_frames, foot, s_frames.pos[foot], J2);
    CHECK(memcmp(J, J2, sizeof J) == 0, "NULL point is the link origin");
    for (int r = 0; r < 6; r++)
        for (int c = 0; c < 3; c++)
            CHECK(J[r * 5 + c] == 0.0, "foot column %d row %d off the chain", c, r);
    quamo_robot_jacobian(&s_robot, &s_frames, 99, NULL, J);
    int zero = 1;
    for (int k = 0; k < 30; k++)
        zero &= J[k] == 0.0;
    CHECK(zero, "bad link zeroes J");
}

/* ---- the frame change ---- */

static void test_frames(void)
{
    const double fwd[3] = {1, 0, 0}, left[3] = {0, 1, 0}, up[3] = {0, 0, 1};
    double s[3];
    quamo_robot_to_smpl_point(fwd, s);
    CHECK(s[0] == 0 && s[1] == 0 && s[2] == 1, "forward -> SMPL +z");
    quamo_robot_to_smpl_point(left, s);
    CHECK(s[0] == 1 && s[1] == 0 && s[2] == 0, "left -> SMPL +x");
    quamo_robot_to_smpl_point(up, s);
    CHECK(s[0] == 0 && s[1] == 1 && s[2] == 0, "up -> SMPL +y");
    uint64_t rng = 77;
    for (int trial = 0; trial < 10; trial++) {
        double rv[3], q[4], qs[4], back[4], v[3], a[3], b[3], vs[3];
        for (int k = 0; k < 3; k++) {
            rv[k] = 4 * check_rng_uniform(&rng) - 2;
            v[k] = check_rng_uniform(&rng) - 0.5;
        }
        quamo_quat_from_rotvec(rv, q);
        quamo_robot_to_smpl_quat(q, qs);
        quamo_quat_rotate(q, v, a);
        quamo_robot_to_smpl_point(a, a);
        quamo_robot_to_smpl_point(v, vs);
        quamo_quat_rotate(qs, vs, b);
        for (int k = 0; k < 3; k++)
            CHECK_NEAR(a[k], b[k], 1e-15);
        quamo_robot_from_smpl_quat(qs, back);
        CHECK(memcmp(back, q, sizeof q) == 0, "quat round trip");
        quamo_robot_from_smpl_point(vs, vs);
        CHECK(memcmp(vs, v, sizeof v) == 0, "point round trip");
    }
}

static void test_resolve(void)
{
    char path[256];
    CHECK(quamo_robot_resolve("g1", "/d", path, sizeof path) == QUAMO_OK &&
              strcmp(path, "/d/robots/unitree_g1/g1_29dof_rev_1_0.urdf") == 0, "g1: %s", path);
    CHECK(quamo_robot_resolve("h1", "/d", path, sizeof path) == QUAMO_OK &&
              strcmp(path, "/d/robots/unitree_h1/h1.urdf") == 0, "h1: %s", path);
    CHECK(quamo_robot_resolve("x/my.urdf", "/d", path, sizeof path) == QUAMO_OK &&
              strcmp(path, "x/my.urdf") == 0, "path: %s", path);
    CHECK(quamo_robot_resolve("t1", "/d", path, sizeof path) == QUAMO_ERR_NOT_FOUND &&
              strstr(quamo_last_error(), "unknown robot 't1'"), "%s", quamo_last_error());
    CHECK(quamo_robot_resolve("g1", "/d", path, 10) == QUAMO_ERR_TOO_BIG, "short buffer");
    CHECK(quamo_robot_resolve("g1", NULL, path, sizeof path) == QUAMO_OK &&
              strncmp(path, quamo_default_data_dir(), strlen(quamo_default_data_dir())) == 0,
          "default data dir: %s", path);
}

/* ---- refusals ---- */

#define S_L2 "<link name='a'/><link name='b'/>"
#define S_LIM "<limit lower='-1' upper='1' velocity='1' effort='1'/>"
#define S_J(name, type, parent, child, extra)                                                  \
    "<joint name='" name "' type='" type "'><parent link='" parent "'/><child link='" child    \
    "'/>" extra "</joint>"

static void s_refused(const char *xml, quamo_err want, const char *needle)
{
    quamo_err err = s_parse(xml);
    CHECK(err == want && strstr(quamo_last_error(), needle) != NULL,
          "want %d '%s', got %d '%s'", want, needle, err, quamo_last_error());
    CHECK(quamo_robot_dof(&s_robot) == 0 && quamo_robot_links(&s_robot) == 0, "zeroed on error");
}

/* links l0..l(links-1), the first `joints` of them chained by continuous joints j1.. */
static const char *s_chain_urdf(int links, int joints)
{
    static char big[64 * 1024];
    size_t o = (size_t)snprintf(big, sizeof big, "<robot>");
    for (int i = 0; i < links; i++)
        o += (size_t)snprintf(big + o, sizeof big - o, "<link name='l%d'/>", i);
    for (int i = 1; i <= joints; i++)
        o += (size_t)snprintf(big + o, sizeof big - o,
                              "<joint name='j%d' type='continuous'><parent link='l%d'/>"
                              "<child link='l%d'/></joint>", i, i - 1, i);
    snprintf(big + o, sizeof big - o, "</robot>");
    return big;
}

static void test_refusals(void)
{
    const quamo_err P = QUAMO_ERR_PARSE;
    s_refused("<robot><link name='a'/>", P, "t.urdf:1: XML:");
    s_refused("<robot>\n<link name='a'>\n</robt>", P, "t.urdf:3: XML:");
    s_refused("<urdf/>", P, "root element <urdf>: expected <robot>");
    s_refused("<robot name='x'/>", P, "without links");
    s_refused("<robot>" S_L2 S_J("j", "fixed", "a", "zz", "") "</robot>", P,
              "joint 'j': child link 'zz' is not defined");
    s_refused("<robot>" S_L2 S_J("j", "fixed", "q", "b", "") "</robot>", P,
              "joint 'j': parent link 'q' is not defined");
    s_refused("<robot>\n<link name='a'/><link name='b'/><link name='c'/>\n"
              S_J("j1", "fixed", "a", "c", "") "\n" S_J("j2", "fixed", "b", "c", "") "</robot>", P,
              "t.urdf:4: joint 'j2': link 'c' has two parents (joint 'j1' at line 3");
    s_refused("<robot>" S_L2 "<link name='c'/>" S_J("j1", "fixed", "b", "c", "")
              S_J("j2", "fixed", "c", "b", "") "</robot>", P, "lies on a cycle");
    s_refused("<robot>" S_L2 S_J("j1", "fixed", "a", "b", "") S_J("j2", "fixed", "b", "a", "")
              "</robot>", P, "no root link");
    s_refused("<robot>" S_L2 S_J("j1", "fixed", "a", "a", "") "</robot>", P, "its own parent");
    s_refused("<robot>" S_L2 "</robot>", P, "links 'b' and 'a' (line 1) are both roots");
    s_refused("<robot>" S_L2 S_J("j", "revolute", "a", "b", "<origin xyz='nan 0 0'/>" S_LIM)
              "</robot>", P, "joint 'j': <origin xyz=\"nan 0 0\">: expected 3 finite numbers");
    s_refused("<robot>" S_L2 S_J("j", "revolute", "a", "b", "<origin xyz='0 1e9 0'/>" S_LIM)
              "</robot>", P, "at most 100 in magnitude");
    s_refused("<robot>" S_L2 S_J("j", "revolute", "a", "b", "<origin rpy='0 0'/>" S_LIM)
              "</robot>", P, "<origin rpy=\"0 0\">: expected 3 finite numbers");
    s_refused("<robot>" S_L2 S_J("j", "revolute", "a", "b", "<origin xyz='0 0 0 4'/>" S_LIM)
              "</robot>", P, "expected 3 numbers");
    s_refused("<robot>" S_L2 S_J("j", "revolute", "a", "b", "<origin xyz='0 0 x'/>" S_LIM)
              "</robot>", P, "<origin xyz=\"0 0 x\">");
    s_refused("<robot>" S_L2 S_J("j", "revolute", "a", "b",
                                 "<limit lower='1' upper='-1' velocity='1' effort='1'/>")
              "</robot>", P, "joint 'j': lower 1 > upper -1: expected lower <= upper");
    s_refused("<robot>" S_L2 S_J("j", "revolute", "a", "b",
                                 "<limit lower='0' upper='1' velocity='inf' effort='1'/>")
              "</robot>", P, "velocity=\"inf\"");
    s_refused("<robot>" S_L2 S_J("j", "revolute", "a", "b",
                                 "<limit lower='0' upper='1' velocity='0' effort='1'/>")
              "</robot>", P, "velocity 0: expected > 0");
    s_refused("<robot>" S_L2 S_J("j", "revolute", "a", "b",
                                 "<limit lower='0' upper='1' velocity='1' effort='-2'/>")
              "</robot>", P, "effort -2: expected >= 0");
    s_refused("<robot>" S_L2 S_J("j", "revolute", "a", "b",
                                 "<limit lower='0' upper='1' effort='1'/>")
              "</robot>", P, "<limit> without velocity");
    s_refused("<robot>" S_L2 S_J("j", "revolute", "a", "b", "") "</robot>", P,
              "joint 'j': no <limit>");
    s_refused("<robot>" S_L2 S_J("j", "revolute", "a", "b", "<axis xyz='0 0 0'/>" S_LIM)
              "</robot>", P, "joint 'j': zero axis");
    s_refused("<robot>" S_L2 S_J("j", "floating", "a", "b", "") "</robot>", P,
              "type 'floating': expected revolute, continuous, prismatic or fixed");
    s_refused("<robot>" S_L2 "<joint type='fixed'/></robot>", P, "<joint> without a name");
    s_refused("<robot>" S_L2 "<joint name='j' type='fixed'><parent link='a'/></joint></robot>", P,
              "joint 'j' without <child");
    s_refused("<robot><link name='a'/><link name='a'/></robot>", P, "link 'a' defined twice");
    s_refused("<robot>" S_L2 "<link/></robot>", P, "<link> without a name");
    s_refused("<robot><link name='a0123456789012345678901234567890123456789012345678901234567890"
              "123'/></robot>", QUAMO_ERR_TOO_BIG, "<link> name of 65 bytes: expected at most 63");
    s_refused("<?xml version='1.0'?>\n<!DOCTYPE r [<!ENTITY x 'y'>]><robot/>",
              QUAMO_ERR_UNSUPPORTED, "t.urdf:2: <!DOCTYPE: a URDF needs no DTD");
    s_refused("<robot><!ENTITY a 'b'></robot>", QUAMO_ERR_UNSUPPORTED, "<!ENTITY");

    /* capacity: 129 links; 65 movable joints; exactly 64 is fine */
    s_refused(s_chain_urdf(QUAMO_ROBOT_MAX_LINKS + 1, 0), QUAMO_ERR_TOO_BIG, "more than 128 links");
    s_refused(s_chain_urdf(QUAMO_ROBOT_MAX_DOF + 2, QUAMO_ROBOT_MAX_DOF + 1), QUAMO_ERR_TOO_BIG,
              "joint 'j65': more than 64 movable joints");
    const char *full = s_chain_urdf(QUAMO_ROBOT_MAX_DOF + 1, QUAMO_ROBOT_MAX_DOF);
    CHECK(s_parse(full) == QUAMO_OK && quamo_robot_dof(&s_robot) == 64, "%s", quamo_last_error());
    static char huge[QUAMO_ROBOT_MAX_FILE_BYTES + 1u];
    quamo_err err = quamo_robot_parse(&s_robot, huge, sizeof huge, "cap");
    CHECK(err == QUAMO_ERR_TOO_BIG && strstr(quamo_last_error(), "cap: 4194305 bytes"), "%s",
          quamo_last_error());

    CHECK(quamo_robot_load(&s_robot, "/nonexistent/x.urdf") == QUAMO_ERR_NOT_FOUND, "missing");
    CHECK(quamo_robot_load(&s_robot, "/dev/null") == QUAMO_ERR_INVALID, "device: %s",
          quamo_last_error());
}

/* A name or value that a message quotes holding a control character (libxml2 refuses "&#27;"
 * but decodes "&#10;" to a newline: "x&#10;[2Jy" is shown as x?[2Jy like the escape), or 1000
 * bytes where the reader keeps no bound (a type, a number list, an element name): refused as
 * before, the message one printable line with the token cut. which: 0 both, 1 the control
 * character only (a name is at most 63 bytes), 2 the long token only (an element name). */
static void s_urdf_hostile(const char *tmpl, int which, const char *expect)
{
    const char *in[2] = {"x&#10;[2Jy", synth_long_token()}, *tok[2] = {SYNTH_ESC_TOKEN,
                                                                        synth_long_token()};
    for (int k = which == 2; k < (which == 1 ? 1 : 2); k++) {
        char *xml = synth_subst(tmpl, in[k]);
        quamo_err err = s_parse(xml);
        CHECK(err == QUAMO_ERR_PARSE, "'%.50s': got %d", tmpl, err);
        synth_check_quoted("t.urdf", quamo_last_error(), expect, tok[k]);
        free(xml);
    }
}

static void test_hostile_names(void)
{
    s_urdf_hostile("<robot>" S_L2 S_J("j", "@", "a", "b", "") "</robot>", 0,
                   "joint 'j': type '@': expected revolute");
    s_urdf_hostile("<robot>" S_L2 S_J("j", "revolute", "a", "b", "<origin xyz='@'/>" S_LIM)
                   "</robot>", 0, "joint 'j': <origin xyz=\"@\">: expected 3 finite numbers");
    s_urdf_hostile("<robot>" S_L2 S_J("j", "revolute", "a", "b", "<origin xyz='0 0 0 @'/>" S_LIM)
                   "</robot>", 0, "joint 'j': <origin xyz=\"0 0 0 @\">: expected 3 numbers");
    s_urdf_hostile("<robot>" S_L2 S_J("j", "revolute", "a", "b", "<limit velocity='@'/>")
                   "</robot>", 0, "joint 'j': <limit velocity=\"@\">: expected 1 finite number");
    s_urdf_hostile("<@/>", 2, "t.urdf:1: root element <@>: expected <robot>");
    /* names: at most 63 bytes, so only the control character */
    s_urdf_hostile("<robot>" S_L2 S_J("@", "floating", "a", "b", "") "</robot>", 1,
                   "joint '@': type 'floating'");
    s_urdf_hostile("<robot>" S_L2 S_J("@", "revolute", "a", "b", "<origin xyz='z'/>") "</robot>",
                   1, "joint '@': <origin xyz=\"z\">");
    s_urdf_hostile("<robot>" S_L2 S_J("j", "fixed", "a", "@", "") "</robot>", 1,
                   "joint 'j': child link '@' is not defined");
    s_urdf_hostile("<robot>" S_L2 S_J("@", "fixed", "a", "zz", "") "</robot>", 1,
                   "joint '@': child link 'zz' is not defined");
    s_urdf_hostile("<robot>" S_L2 S_J("@", "fixed", "a", "b", "<parent link='a'/>") "</robot>", 1,
                   "joint '@': a second <parent>");
    s_urdf_hostile("<robot><link name='@'/><link name='@'/></robot>", 1,
                   "link '@' defined twice");
    s_urdf_hostile("<robot>" S_L2 S_J("@", "revolute", "a", "b", "") "</robot>", 1,
                   "joint '@': no <limit>");
    s_urdf_hostile("<robot>" S_L2 S_J("@", "revolute", "a", "b",
                                      "<limit lower='1' upper='-1' velocity='1' effort='1'/>")
                   "</robot>", 1, "joint '@': lower 1 > upper -1");
    s_urdf_hostile("<robot>" S_L2 S_J("@", "revolute", "a", "b",
                                      "<axis xyz='0 0 0'/>" S_LIM) "</robot>", 1,
                   "joint '@': zero axis");
    s_urdf_hostile("<robot>" S_L2 S_J("@", "fixed", "a", "b", "") S_J("@", "fixed", "a", "b", "")
                   "</robot>", 1, "joint '@' defined twice");
    s_urdf_hostile("<robot>" S_L2 "<joint name='@' type='fixed'><parent link='a'/></joint></robot>",
                   1, "joint '@' without <child");
    s_urdf_hostile("<robot>" S_L2 S_J("@", "fixed", "b", "b", "") "</robot>", 1,
                   "joint '@': link 'b' is its own parent");
    s_urdf_hostile("<robot><link name='a'/><link name='@'/></robot>", 1,
                   "links '@' and 'a' (line 1) are both roots");
    s_urdf_hostile("<robot><link name='a'/><link name='b'/><link name='@'/>"
                   S_J("j1", "fixed", "a", "@", "") S_J("j2", "fixed", "b", "@", "") "</robot>", 1,
                   "joint 'j2': link '@' has two parents (joint 'j1'");
    s_urdf_hostile("<robot><link name='a'/><link name='b'/><link name='c'/>"
                   S_J("@", "fixed", "a", "c", "") S_J("j2", "fixed", "b", "c", "") "</robot>", 1,
                   "(joint '@' at line 1 already names it");
    s_urdf_hostile("<robot><link name='a'/><link name='@'/><link name='b'/>"
                   S_J("j1", "fixed", "b", "@", "") S_J("j2", "fixed", "@", "b", "") "</robot>", 1,
                   "joint 'j1': link '@' lies on a cycle (not reachable from the root 'a')");
}

/* ---- G1 and H1 from the shared data, checked against the file text ---- */

/* The value of attribute attr="..." in text[from, to), or NAN. */
static double s_attr(const char *from, const char *to, const char *attr)
{
    char key[32];
    snprintf(key, sizeof key, " %s=\"", attr);
    const char *p = strstr(from, key);
    return p && p < to ? strtod(p + strlen(key), NULL) : NAN;
}

/* Every `<joint name="N" type="revolute">` of the file text, outside comments, in order:
 * its dof index, name and <limit> must match what the reader made of it. */
static void s_check_against_text(const char *file, int want_dof)
{
    FILE *f = fopen(file, "rb");
    static char text[1 << 20];
    size_t n = f ? fread(text, 1, sizeof text - 1, f) : 0;
    if (f)
        fclose(f);
    text[n] = '\0';
    /* blank the comments (the G1 and H1 files hold a commented-out floating joint) */
    for (char *c = strstr(text, "<!--"); c; c = strstr(c, "<!--")) {
        char *e = strstr(c, "-->");
        if (!e)
            break;
        memset(c, ' ', (size_t)(e + 3 - c));
    }
    int dof = 0;
    for (const char *p = strstr(text, "<joint name=\""); p; p = strstr(p + 1, "<joint name=\"")) {
        const char *name = p + 13, *end = strchr(name, '"'), *close = strstr(p, "</joint>");
        if (!strstr(end, "type=\"revolute\"") || strstr(end, "type=\"revolute\"") > end + 20)
            continue;
        char jn[QUAMO_ROBOT_NAME_MAX];
        snprintf(jn, sizeof jn, "%.*s", (int)(end - name), name);
        const char *lim = strstr(p, "<limit");
        const quamo_robot_limits *l = quamo_robot_dof_limits(&s_robot, dof);
        CHECK(l && quamo_robot_dof_index(&s_robot, jn) == dof, "%s: dof %d", jn, dof);
        if (l)
            CHECK(l->lower == s_attr(lim, close, "lower") && l->upper == s_attr(lim, close, "upper")
                      && l->velocity == s_attr(lim, close, "velocity") &&
                      l->effort == s_attr(lim, close, "effort"),
                  "%s limits", jn);
        dof++;
    }
    CHECK(dof == want_dof, "%s: %d revolute joints in the text", file, dof);
}

static int test_shared_robots(void)
{
    const char *data = check_data_dir_or_null("robots/unitree_g1/g1_29dof_rev_1_0.urdf");
    if (!data)
        return 0;
    char path[512];
    CHECK(quamo_robot_resolve("g1", data, path, sizeof path) == QUAMO_OK, "resolve");
    CHECK(quamo_robot_load(&s_robot, path) == QUAMO_OK, "%s", quamo_last_error());
    CHECK(quamo_robot_dof(&s_robot) == 29, "G1 dof %d", quamo_robot_dof(&s_robot));
    CHECK(strcmp(quamo_robot_link_name(&s_robot, 0), "pelvis") == 0, "G1 root");
    s_check_against_text(path, 29);
    /* by eye in the file: left_knee_joint -0.087267..2.8798, velocity 20, effort 139; dof 0 is
     * left_hip_pitch_joint; the left hip pitch link sits at (0, 0.064452, -0.1027) */
    const quamo_robot_limits *k = quamo_robot_dof_limits(&s_robot, 3);
    CHECK(strcmp(quamo_robot_dof_name(&s_robot, 3), "left_knee_joint") == 0 &&
              k->lower == -0.087267 && k->upper == 2.8798 && k->velocity == 20 && k->effort == 139,
          "G1 knee");
    CHECK(strcmp(quamo_robot_dof_name(&s_robot, 0), "left_hip_pitch_joint") == 0, "G1 dof 0");
    double q[QUAMO_ROBOT_MAX_DOF] = {0};
    quamo_robot_fk(&s_robot, q, &s_frames);
    int hp = quamo_robot_link_index(&s_robot, "left_hip_pitch_link");
    CHECK(hp > 0 && s_frames.pos[hp][0] == 0 && s_frames.pos[hp][1] == 0.064452 &&
              s_frames.pos[hp][2] == -0.1027, "G1 hip pitch link");
    CHECK(quamo_robot_link_index(&s_robot, "head_link") > 0, "fixed-joint links are kept");
    s_check_jacobian("G1", 99);

    if (!(data = check_data_dir_or_null("robots/unitree_h1/h1.urdf")))
        return 0;
    CHECK(quamo_robot_resolve("h1", data, path, sizeof path) == QUAMO_OK, "resolve");
    CHECK(quamo_robot_load(&s_robot, path) == QUAMO_OK, "%s", quamo_last_error());
    CHECK(quamo_robot_dof(&s_robot) == 19, "H1 dof %d", quamo_robot_dof(&s_robot));
    s_check_against_text(path, 19);
    /* by eye: left_hip_yaw_joint (dof 0) -0.43..0.43, effort 200, velocity 23 */
    const quamo_robot_limits *y = quamo_robot_dof_limits(&s_robot, 0);
    CHECK(strcmp(quamo_robot_dof_name(&s_robot, 0), "left_hip_yaw_joint") == 0 &&
              y->lower == -0.43 && y->upper == 0.43 && y->effort == 200 && y->velocity == 23,
          "H1 hip yaw");
    s_check_jacobian("H1", 7);
    return 1;
}

int main(void)
{
    test_two_link();
    test_three_link();
    test_rpy();
    test_jacobian();
    test_frames();
    test_resolve();
    test_refusals();
    test_hostile_names();
    const int ran = test_shared_robots();
    const int rc = check_report();
    return rc ? rc : ran ? 0 : 77;
}
