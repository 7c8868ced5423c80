/* Order statistics of timing samples (quamo/stats.h). */
#include "quamo/stats.h"

#include <stdlib.h>
#include <string.h>

static int s_cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

void quamo_stats_sort(double *v, size_t n)
{
    if (n > 1) qsort(v, n, sizeof *v, s_cmp_double);
}

double quamo_stats_quantile_sorted(const double *sorted, size_t n, double q)
{
    if (n == 0) return 0;
    if (!(q > 0)) q = 0;
    if (q > 1) q = 1;
    return sorted[(size_t)(q * (double)(n - 1))];
}

double quamo_stats_median(double *v, size_t n)
{
    if (n == 0) return 0;
    quamo_stats_sort(v, n);
    return v[n / 2];
}

void quamo_stats_of(double *v, size_t n, quamo_stats *dest)
{
    memset(dest, 0, sizeof *dest);
    if (n == 0) return;
    quamo_stats_sort(v, n);
    dest->p50 = v[n / 2];
    dest->p99 = quamo_stats_quantile_sorted(v, n, 0.99);
    dest->max = v[n - 1];
    dest->n = n;
}

quamo_err quamo_stats_of_copy(const double *v, size_t n, quamo_stats *dest)
{
    memset(dest, 0, sizeof *dest);
    if (n == 0) return QUAMO_OK;
    if (n > SIZE_MAX / sizeof *v) return quamo_fail(QUAMO_ERR_NOMEM, "stats: %zu samples", n);
    double *s = malloc(n * sizeof *s);
    if (!s) return quamo_fail(QUAMO_ERR_NOMEM, "stats: no memory for %zu samples", n);
    memcpy(s, v, n * sizeof *s);
    quamo_stats_of(s, n, dest);
    free(s);
    return QUAMO_OK;
}
