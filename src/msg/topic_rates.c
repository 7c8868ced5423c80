/* Per-topic arrival statistics (quamo/topic_rates.h, used by tools/hz.c). */
#include "quamo/topic_rates.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static void s_count(quamo_topic_counts *c, const quamo_sub_msg *m)
{
    c->count++;
    c->bytes += m->size;
    switch (m->seq_state) {
    case QUAMO_SEQ_GAP:
        c->gaps++;
        c->missing += m->seq_missing;
        break;
    case QUAMO_SEQ_DUPLICATE:
        c->duplicates++;
        break;
    case QUAMO_SEQ_OUT_OF_ORDER:
        c->late++;
        break;
    case QUAMO_SEQ_RESTART:
        c->restarts++;
        break;
    default:
        break;
    }
}

quamo_topic_rate *quamo_topic_rates_add(quamo_topic_rates *table, const quamo_sub_msg *m)
{
    quamo_topic_rate *t = NULL;
    for (int k = 0; k < table->n_topics && !t; k++)
        if (strcmp(table->topics[k].name, m->topic) == 0) t = &table->topics[k];
    if (!t) {
        if (table->n_topics == QUAMO_TOPIC_RATES_MAX) {
            table->untracked++;
            return NULL;
        }
        t = &table->topics[table->n_topics++];
        memset(t, 0, sizeof *t);
        snprintf(t->name, sizeof t->name, "%s", m->topic);
    }
    if (t->last_ns) {
        double dt = (double)(m->recv_ns - t->last_ns) / 1e9;
        t->sum_dt += dt;
        t->sum_dt2 += dt * dt;
        t->n_dt++;
    }
    t->last_ns = m->recv_ns;
    s_count(&t->period, m);
    s_count(&t->total, m);
    return t;
}

void quamo_topic_rate_figures(const quamo_topic_rate *s, double period_s, quamo_topic_figures *dest)
{
    double mean = s->n_dt ? s->sum_dt / (double)s->n_dt : 0;
    double var =
        s->n_dt > 1 ? (s->sum_dt2 - (double)s->n_dt * mean * mean) / (double)(s->n_dt - 1) : 0;
    dest->rate_hz = (double)s->period.count / period_s;
    dest->mean_interval_s = mean;
    dest->jitter_s = var > 0 ? sqrt(var) : 0;
    dest->bytes_per_s = (double)s->period.bytes / period_s;
}

void quamo_topic_rate_next_period(quamo_topic_rate *s)
{
    memset(&s->period, 0, sizeof s->period);
    s->sum_dt = s->sum_dt2 = 0;
    s->n_dt = 0;
}
