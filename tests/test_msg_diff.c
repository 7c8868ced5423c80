/* test_msg_diff.c — the protobuf comparator on hand-built BodyPose messages: equal messages,
 * a float within and over tolerance (absolute below 1, relative above), an ignored path and its
 * sub-fields, a repeated-field length difference, a nested string, NaN against NaN, the first
 * difference in words and per-path maxima over several messages. */
#include "check.h"

#include "quamo/msg_diff.h"
#include "quamo/quamo.pb-c.h"

#include <string.h>

typedef struct {
    Quamo__BodyPose bp;
    Quamo__Header h;
    Quamo__TraceHop hop, *hops[1];
    float rot[96], root[3];
} s_pose;

static void s_make(s_pose *p)
{
    memset(p, 0, sizeof *p);
    quamo__body_pose__init(&p->bp);
    quamo__header__init(&p->h);
    quamo__trace_hop__init(&p->hop);
    p->h.stamp_ns = 1000;
    p->h.seq = 7;
    p->h.source = "test";
    p->hop.node = "filter";
    p->hops[0] = &p->hop;
    p->h.n_trace = 1;
    p->h.trace = p->hops;
    for (int i = 0; i < 96; i++)
        p->rot[i] = 0.01f * (float)i;
    p->root[0] = 0.5f, p->root[1] = 120.0f, p->root[2] = -3.0f;
    p->bp.header = &p->h;
    p->bp.n_rotations = 96;
    p->bp.rotations = p->rot;
    p->bp.n_root_translation = 3;
    p->bp.root_translation = p->root;
}

static const quamo_msg_diff_path *s_find(const quamo_msg_diff *d, const char *path)
{
    for (int i = 0; i < d->n_paths; i++)
        if (!strcmp(d->paths[i].path, path)) return &d->paths[i];
    return NULL;
}

static int s_differs(quamo_msg_diff *d, const s_pose *a, const s_pose *b)
{
    quamo_msg_diff_reset(d);
    quamo_msg_diff_begin(d, 0);
    quamo_msg_diff_compare(d, &a->bp.base, &b->bp.base);
    return d->msg_differs;
}

int main(void)
{
    static s_pose a, b;
    static quamo_msg_diff d;
    quamo_msg_diff_init(&d, 1e-3, NULL, 0);
    s_make(&a);
    s_make(&b);
    CHECK(!s_differs(&d, &a, &b) && d.first[0] == '\0', "equal messages differ: %s", d.first);
    const quamo_msg_diff_path *p = s_find(&d, "rotations");
    CHECK(p && p->max_diff == 0 && p->mismatches == 0, "rotations path of equal messages");
    p = s_find(&d, "header.seq");
    CHECK(p && p->max_diff == -1, "integer paths carry no float difference");

    /* absolute tolerance below 1: 0.5 + 9e-4 passes, 0.5 + 2e-3 does not */
    b.root[0] = 0.5f + 9e-4f;
    CHECK(!s_differs(&d, &a, &b), "within tolerance: %s", d.first);
    p = s_find(&d, "root_translation");
    CHECK(p && p->max_diff > 8e-4 && p->max_diff < 1e-3, "max |diff| %g", p ? p->max_diff : -1);
    b.root[0] = 0.5f + 2e-3f;
    CHECK(s_differs(&d, &a, &b), "over tolerance not seen");
    CHECK(strstr(d.first, "message 0: root_translation: [0] expected 0.5") != NULL, "first: %s",
          d.first);
    b.root[0] = a.root[0];
    /* relative above 1: 120 * 1e-3 = 0.12 allowed */
    b.root[1] = 120.1f;
    CHECK(!s_differs(&d, &a, &b), "relative tolerance: %s", d.first);
    b.root[1] = 120.2f;
    CHECK(s_differs(&d, &a, &b), "relative tolerance exceeded");
    b.root[1] = a.root[1];

    /* NaN equals NaN, NaN against a number does not */
    a.rot[5] = b.rot[5] = NAN;
    CHECK(!s_differs(&d, &a, &b), "NaN vs NaN: %s", d.first);
    b.rot[5] = 0;
    CHECK(s_differs(&d, &a, &b), "NaN vs 0");
    a.rot[5] = b.rot[5] = 0.05f;

    /* nested string, then the same path ignored, and ignored through its parent */
    b.hop.node = "other";
    CHECK(s_differs(&d, &a, &b) && strstr(d.first, "header.trace.node") != NULL, "first: %s",
          d.first);
    const char *ign1[] = {"header.trace.node"}, *ign2[] = {"header"}, *ign3[] = {"header.tr"};
    quamo_msg_diff_init(&d, 1e-3, ign1, 1);
    CHECK(!s_differs(&d, &a, &b), "ignored path still compared: %s", d.first);
    quamo_msg_diff_init(&d, 1e-3, ign2, 1);
    CHECK(!s_differs(&d, &a, &b) && !s_find(&d, "header.seq"), "prefix covers its sub-fields");
    quamo_msg_diff_init(&d, 1e-3, ign3, 1);
    CHECK(s_differs(&d, &a, &b), "a partial name is not a prefix path");
    b.hop.node = "filter";
    CHECK(quamo_msg_diff_ignored(&d, "header.tr") && !quamo_msg_diff_ignored(&d, "header.trace"),
          "ignored()");

    /* repeated length difference: reported, the common prefix still compared */
    quamo_msg_diff_init(&d, 1e-3, NULL, 0);
    b.bp.n_rotations = 92;
    CHECK(s_differs(&d, &a, &b), "length difference not seen");
    CHECK(strstr(d.first, "rotations: expected 96 values, got 92") != NULL, "first: %s", d.first);
    p = s_find(&d, "rotations");
    CHECK(p && p->mismatches == 1 && p->max_diff == 0, "prefix compared equal");
    b.bp.n_rotations = 96;

    /* over several messages: maxima accumulate, the first difference stays the first */
    quamo_msg_diff_reset(&d);
    for (int m = 0; m < 3; m++) {
        b.rot[10] = a.rot[10] + (m == 1 ? 0.5f : 0.0f) + (m == 2 ? 0.1f : 0.0f);
        quamo_msg_diff_begin(&d, (uint64_t)m);
        quamo_msg_diff_compare(&d, &a.bp.base, &b.bp.base);
        CHECK(d.msg_differs == (m > 0), "message %d differs %d", m, d.msg_differs);
    }
    p = s_find(&d, "rotations");
    CHECK(p && p->mismatches == 2 && fabs(p->max_diff - 0.5) < 1e-6, "max %g, %llu mismatches",
          p ? p->max_diff : -1, p ? (unsigned long long)p->mismatches : 0ull);
    CHECK(strncmp(d.first, "message 1: rotations: [10]", 26) == 0, "first: %s", d.first);

    /* a caller-found difference and different types */
    quamo_msg_diff_reset(&d);
    quamo_msg_diff_begin(&d, 4);
    quamo_msg_diff_note(&d, "log_time", "expected %d, got %d", 1, 2);
    CHECK(d.msg_differs && !strcmp(d.first, "message 4: log_time: expected 1, got 2"), "note: %s",
          d.first);
    quamo_msg_diff_reset(&d);
    quamo_msg_diff_begin(&d, 0);
    quamo_msg_diff_compare(&d, &a.bp.base, &a.h.base);
    CHECK(d.msg_differs && strstr(d.first, "types differ"), "types: %s", d.first);
    return check_report();
}
