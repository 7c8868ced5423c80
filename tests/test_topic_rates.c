/* test_topic_rates.c — per-topic arrival statistics on hand-made messages: rate, mean interval
 * and jitter against values computed here, seq states counted per period and in total, a new
 * period keeps the totals, a full table counts the rest as untracked. */
#include "check.h"

#include "quamo/topic_rates.h"

#include <string.h>

static quamo_sub_msg s_msg(const char *topic, int64_t recv_ns, size_t size, quamo_seq_state st,
                           uint64_t missing)
{
    quamo_sub_msg m;
    memset(&m, 0, sizeof m);
    m.topic = topic;
    m.recv_ns = recv_ns;
    m.size = size;
    m.seq_state = st;
    m.seq_missing = missing;
    return m;
}

int main(void)
{
    static quamo_topic_rates t;
    /* a/b: arrivals at 0, 10, 30, 40 ms; c: one message */
    const int64_t at[4] = {0, 10000000, 30000000, 40000000};
    const quamo_seq_state st[4] = {QUAMO_SEQ_FIRST, QUAMO_SEQ_OK, QUAMO_SEQ_GAP,
                                   QUAMO_SEQ_DUPLICATE};
    for (int i = 0; i < 4; i++) {
        quamo_sub_msg m = s_msg("a/b", 1000000000LL + at[i], 100, st[i], i == 2 ? 3 : 0);
        CHECK(quamo_topic_rates_add(&t, &m) == &t.topics[0], "entry of a/b");
    }
    quamo_sub_msg c = s_msg("c", 5, 7, QUAMO_SEQ_RESTART, 0);
    CHECK(quamo_topic_rates_add(&t, &c) == &t.topics[1], "entry of c");
    CHECK(t.n_topics == 2 && !strcmp(t.topics[0].name, "a/b"), "two topics in arrival order");

    quamo_topic_figures f;
    quamo_topic_rate_figures(&t.topics[0], 2.0, &f);
    CHECK_NEAR(f.rate_hz, 2.0, 1e-12);
    CHECK_NEAR(f.bytes_per_s, 200.0, 1e-12);
    /* intervals 10, 20, 10 ms: mean 40/3 ms, sample sd sqrt(((10-m)^2*2+(20-m)^2)/2) */
    double mean = 0.04 / 3, sd = sqrt((2 * pow(0.01 - mean, 2) + pow(0.02 - mean, 2)) / 2);
    CHECK_NEAR(f.mean_interval_s, mean, 1e-12);
    CHECK_NEAR(f.jitter_s, sd, 1e-9);
    const quamo_topic_counts *p = &t.topics[0].period;
    CHECK(p->count == 4 && p->bytes == 400 && p->gaps == 1 && p->missing == 3 &&
              p->duplicates == 1 && p->late == 0 && p->restarts == 0,
          "period counts");
    CHECK(t.topics[1].period.restarts == 1, "restart counted");
    quamo_topic_rate_figures(&t.topics[1], 1.0, &f);
    CHECK(f.mean_interval_s == 0 && f.jitter_s == 0, "one message: no interval");

    quamo_topic_rate_next_period(&t.topics[0]);
    CHECK(t.topics[0].period.count == 0 && t.topics[0].n_dt == 0, "new period");
    quamo_sub_msg late = s_msg("a/b", 1000000000LL + 45000000, 50, QUAMO_SEQ_OUT_OF_ORDER, 0);
    quamo_topic_rates_add(&t, &late);
    quamo_topic_rate_figures(&t.topics[0], 1.0, &f);
    CHECK_NEAR(f.mean_interval_s, 0.005, 1e-12); /* from the last arrival of the period before */
    CHECK(t.topics[0].period.late == 1 && t.topics[0].total.count == 5 &&
              t.topics[0].total.bytes == 450 && t.topics[0].total.gaps == 1,
          "totals kept");

    for (int k = 2; k < QUAMO_TOPIC_RATES_MAX; k++) {
        char name[16];
        snprintf(name, sizeof name, "t%d", k);
        quamo_sub_msg m = s_msg(name, 1, 1, QUAMO_SEQ_UNKNOWN, 0);
        quamo_topic_rates_add(&t, &m);
    }
    quamo_sub_msg extra = s_msg("one/more", 1, 1, QUAMO_SEQ_UNKNOWN, 0);
    CHECK(quamo_topic_rates_add(&t, &extra) == NULL && t.untracked == 1, "full table");
    CHECK(quamo_topic_rates_add(&t, &c) == &t.topics[1], "known topics still counted");
    return check_report();
}
