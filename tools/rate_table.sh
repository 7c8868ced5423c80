#!/usr/bin/env bash
# The rate table of docs/learn.md: learned and fixed-gain QuaMo against the raw input on the
# TEST split (or --split validation), as a whole and clip by clip, at every rate and noise
# preset, with quamo-eval (noise seed 1, or --passes P pooled from it; the clips' figures are
# the split run's own).
# Usage: tools/rate_table.sh [BUILD_DIR] [--weights FILE] [--rates "10 15 ..."]
#                            [--noises "hmr2 ..."] [--split test|validation] [--passes P]
# Prints a markdown table per preset (MPJPE and Accel as % of raw: the split, then the worst
# clip and its name), a line counting the cells above raw, the split cells above raw to two
# decimals, and quamo-train's validation score computed on the split's clips. Needs
# ../shared/data.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=$here/build
weights=()
rates="10 15 25 30 60 120 240"
noises="hmr2 trace blazepose"
split=test
passes=1
while [ $# -gt 0 ]; do
    case $1 in
    --weights) weights=(--weights "$2"); shift 2 ;;
    --rates) rates=$2; shift 2 ;;
    --noises) noises=$2; shift 2 ;;
    --split) split=$2; shift 2 ;;
    --passes) passes=$2; shift 2 ;;
    -h | --help) sed -n '2,11p' "$0" | cut -c3-; exit 0 ;;
    -*) echo "rate_table: unknown option $1 (see --help)" >&2; exit 2 ;;
    *) build=$1; shift ;;
    esac
done
bin=$build/bin
data=${QUAMO_DATA:-$here/../shared/data}
[ -x "$bin/quamo-eval" ] || { echo "rate_table: no $bin/quamo-eval (build first)" >&2; exit 1; }
[ -d "$data/mocap" ] || { echo "rate_table: no shared data at $data" >&2; exit 1; }
case $split in
test | validation) ;;
*) echo "rate_table: --split $split: expected test or validation" >&2; exit 2 ;;
esac
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# one quamo-eval per rate and preset: the split as a whole (--csv) and each of its clips, from
# the same run (--clips-csv), as rows tagged "split" or the clip's short name
for noise in $noises; do
    for rate in $rates; do
        QUAMO_DATA=$data "$bin/quamo-eval" --split "$split" --rate "$rate" --noise "$noise" \
            --passes "$passes" --methods raw,quamo-fixed,quamo "${weights[@]}" -q --csv "$tmp/split.csv" \
            --clips-csv "$tmp/clips.csv" >/dev/null
        sed 1d "$tmp/split.csv" | sed "s|^|split,|" >>"$tmp/rows"
        sed 1d "$tmp/clips.csv" | awk -F, -v OFS=, '{ n = split($1, p, "_"); $1 = n > 1 ? p[1] "_" p[2] : $1;
                                                      $4 = $4 OFS "1"; print }' >>"$tmp/rows"
    done
done
# rows: clip,method,noise,rate_hz,clips,frames,mpjpe,pa,accel,...
awk -F, -v split_name="$(echo "$split" | tr a-z A-Z)" '
{ k = $1 SUBSEP $3 SUBSEP $4; m[k, $2] = $7; a[k, $2] = $9; rates[$3, $4] = 1; clip[$1] = 1 }
END {
    n = split("hmr2 trace blazepose", ns, " ")
    for (ni = 1; ni <= n; ni++) {
        noise = ns[ni]; have = 0
        for (r in rates) { split(r, p, SUBSEP); if (p[1] == noise) have = 1 }
        if (!have) continue
        printf "\n%s: MPJPE / Accel in %% of raw (%s split; worst clip)\n\n", noise, split_name
        printf "| rate | raw MPJPE / Accel | learned, split | learned, worst clip | fixed, split | fixed, worst clip |\n"
        printf "|---:|---:|---:|---|---:|---|\n"
        nr = 0
        for (r in rates) { split(r, p, SUBSEP); if (p[1] == noise) hz[++nr] = p[2] + 0 }
        for (i = 1; i <= nr; i++) for (j = i + 1; j <= nr; j++) if (hz[j] < hz[i]) { t = hz[i]; hz[i] = hz[j]; hz[j] = t }
        for (i = 1; i <= nr; i++) {
            rate = hz[i]; ks = "split" SUBSEP noise SUBSEP rate
            line = sprintf("| %d | %.1f / %.2f", rate, m[ks, "raw"], a[ks, "raw"])
            split("quamo quamo-fixed", ms, " ")
            for (mi = 1; mi <= 2; mi++) {
                me = ms[mi]
                rm = 100 * m[ks, me] / m[ks, "raw"]; ra = 100 * a[ks, me] / a[ks, "raw"]
                judged = me == "quamo" || (rate >= 15 && rate <= 120) # fixed: judged at 15-120 Hz
                cells[me] += 2 * judged; over[me] += judged * ((rm > 100) + (ra > 100))
                worst = 0; wname = ""
                for (c in clip) {
                    if (c == "split") continue
                    kc = c SUBSEP noise SUBSEP rate
                    cm = 100 * m[kc, me] / m[kc, "raw"]; ca = 100 * a[kc, me] / a[kc, "raw"]
                    cells[me] += 2 * judged; over[me] += judged * ((cm > 100) + (ca > 100))
                    w = cm > ca ? cm : ca
                    if (w > worst) { worst = w; wname = sprintf("%s %.0f / %.0f", c, cm, ca) }
                }
                line = line sprintf(" | %.0f / %.0f | %s", rm, ra, wname)
            }
            print line " |"
        }
    }
    printf "\nabove raw (split and clips, MPJPE and Accel): learned %d of %d cells (every rate), fixed %d of %d (15-120 Hz)\n",
           over["quamo"], cells["quamo"], over["quamo-fixed"], cells["quamo-fixed"]
    # the split cells above raw to two decimals, and quamo-train'"'"'s validation score computed on
    # this split'"'"'s clips (mean over clip cells of MPJPE/raw + Accel/raw + 4 x their excess over 1)
    for (k in m) {
        split(k, p, SUBSEP); me = p[4]
        if (me == "raw" || p[1] != "split") continue
        if (me == "quamo-fixed" && (p[3] < 15 || p[3] > 120)) continue
        ks = p[1] SUBSEP p[2] SUBSEP p[3]
        rm = 100 * m[k] / m[ks, "raw"]; ra = 100 * a[k] / a[ks, "raw"]
        if (rm > 100) printf "split cell above raw: %s %s %d Hz MPJPE %.2f %%\n", me, p[2], p[3], rm
        if (ra > 100) printf "split cell above raw: %s %s %d Hz Accel %.2f %%\n", me, p[2], p[3], ra
    }
    sm = sa = se = nc = 0
    for (k in m) {
        split(k, p, SUBSEP)
        if (p[4] != "quamo" || p[1] == "split") continue
        ks = p[1] SUBSEP p[2] SUBSEP p[3]
        rm = m[k] / m[ks, "raw"]; ra = a[k] / a[ks, "raw"]
        sm += rm; sa += ra; se += (rm > 1 ? rm - 1 : 0) + (ra > 1 ? ra - 1 : 0); nc++
    }
    if (nc) printf "learned, the training'"'"'s score on the %d clip cells: %.4f (MPJPE/raw %.4f, Accel/raw %.4f, excess %.4f)\n",
                   nc, (sm + sa + 4 * se) / nc, sm / nc, sa / nc, se / nc
}' "$tmp/rows"
