// metrics.js — the live figures the page shows, with the definitions of src/eval/metrics.c:
// root-relative positions r_j = P_j − P_0 (neutral-body FK), MPJPE = mean over joints of
// ‖r_est − r_truth‖, Accel = mean over joints of ‖(e_a − 2e_b + e_c) − (g_a − 2g_b + g_c)‖ over
// three frames whose seqs follow each other; millimetres (mm/frame² for Accel).
//
// Two modes, chosen by what arrives:
//  - "truth": a pose/truth stream is present (quamo-play-mocap publishes one). raw and
//    filtered frames are paired with the truth frame of the same (source, track, stamp), as
//    quamo-compare pairs them; seqs are the truth's.
//  - "difference": no truth seen. MPJPE becomes the raw-vs-filtered distance (raw and filtered
//    frames of the same stamp: what the filter changed), and Accel each stream's own
//    acceleration (‖e_a − 2e_b + e_c‖, no truth subtracted; seqs are the stream's).
// Figures are means over the last WINDOW values; bounded: at most KEEP frames are remembered
// for pairing.

import { JOINTS } from "./smpl.js";

const WINDOW = 120;
const KEEP = 256;
const MARKS = 4096; // 68 s at 60 Hz

function rel(pos) {
  const r = new Float64Array(JOINTS * 3);
  for (let j = 0; j < JOINTS; j++)
    for (let k = 0; k < 3; k++) r[3 * j + k] = pos[3 * j + k] - pos[k];
  return r;
}

function meanDist(a, b) {
  let s = 0;
  for (let j = 0; j < JOINTS; j++)
    s += Math.hypot(a[3 * j] - b[3 * j], a[3 * j + 1] - b[3 * j + 1], a[3 * j + 2] - b[3 * j + 2]);
  return (1000 * s) / JOINTS;
}

// Mean over joints of ‖(a − 2b + c) − (ga − 2gb + gc)‖ (g = null: no truth term), mm.
function meanAccel(a, b, c, ga, gb, gc) {
  let s = 0;
  for (let j = 0; j < JOINTS; j++) {
    const d = [0, 0, 0];
    for (let k = 0; k < 3; k++) {
      const i = 3 * j + k;
      d[k] = a[i] - 2 * b[i] + c[i] - (ga ? ga[i] - 2 * gb[i] + gc[i] : 0);
    }
    s += Math.hypot(d[0], d[1], d[2]);
  }
  return (1000 * s) / JOINTS;
}

// The mean of the last WINDOW values (shown), and of those of frames stamped in a given span
// (exposed for tests, which compare it with quamo-compare's figure over the same frames): the
// running sums after each of the last MARKS values, with the value's frame stamp (ms), so a
// question that comes late, or a backlog drawn late, changes nothing.
class Rolling {
  constructor() {
    this.v = [];
    this.sum = 0;
    this.allSum = 0;
    this.count = 0;
    this.marks = []; // [stamp ms, allSum, count] after each of the last MARKS values
  }
  add(x, stampMs) {
    if (!Number.isFinite(x)) return;
    this.v.push(x);
    this.sum += x;
    this.allSum += x;
    this.count++;
    if (this.v.length > WINDOW) this.sum -= this.v.shift();
    this.marks.push([stampMs, this.allSum, this.count]);
    if (this.marks.length > MARKS) this.marks.shift();
  }
  mean() {
    return this.v.length ? this.sum / this.v.length : NaN;
  }
  // {mean, count} of the values of frames stamped from fromMs to toMs: the running sums after
  // the last value stamped at or before toMs less those after the last one stamped before
  // fromMs; NaN and 0 when there is none, or the span reaches back past the values kept
  between(fromMs, toMs) {
    const last = (ok) => {
      let i = this.marks.length - 1;
      while (i >= 0 && !ok(this.marks[i][0])) i--;
      return i;
    };
    const e = last((t) => t <= toMs), b = last((t) => t < fromMs);
    if (e < 0 || (b < 0 && this.count > this.marks.length)) return { mean: NaN, count: 0 };
    const [, s0, n0] = b < 0 ? [0, 0, 0] : this.marks[b];
    const n = this.marks[e][2] - n0;
    return n > 0 ? { mean: (this.marks[e][1] - s0) / n, count: n } : { mean: NaN, count: 0 };
  }
}

// A bounded map: the oldest key goes when more than KEEP are held.
class Recent extends Map {
  set(k, v) {
    super.set(k, v);
    if (this.size > KEEP) this.delete(this.keys().next().value);
    return this;
  }
}

export class LiveMetrics {
  constructor() {
    this.truth = new Recent(); // frame key -> {rel, seq}
    this.waiting = new Recent(); // kind + frame key -> {kind, stream, rel} (truth not yet seen)
    this.lastOf = { raw: new Recent(), filtered: new Recent() }; // frame key -> rel (difference mode)
    this.history = new Map(); // kind + stream -> last two {seq, e, g}
    this.mpjpe = { raw: new Rolling(), filtered: new Rolling(), diff: new Rolling() };
    this.accel = { raw: new Rolling(), filtered: new Rolling() };
    this.truthSeen = false;
  }

  // {mpjpe: {raw, filtered, diff}, accel: {raw, filtered}} of f(Rolling), e.g. r => r.mean()
  figures(f) {
    const o = { mpjpe: {}, accel: {} };
    for (const k of ["raw", "filtered", "diff"]) o.mpjpe[k] = f(this.mpjpe[k]);
    for (const k of ["raw", "filtered"]) o.accel[k] = f(this.accel[k]);
    return o;
  }

  get mode() {
    return this.truthSeen ? "truth" : "difference";
  }

  // kind: "raw" | "filtered" | "truth"; header from wire.js; pos: FK positions (72 numbers).
  add(kind, header, pos) {
    const ms = Number(header.stampNs / 1000000n);
    const stream = `${header.source}|${header.trackId}`;
    const key = `${stream}|${header.stampNs}`;
    const r = rel(pos);
    if (kind === "truth") {
      this.truthSeen = true;
      this.truth.set(key, { rel: r, seq: header.seq });
      for (const k of ["raw", "filtered"]) {
        const w = this.waiting.get(k + key);
        if (w) this.waiting.delete(k + key), this.pairTruth(k, stream, w.rel, this.truth.get(key), ms);
      }
      return;
    }
    if (this.truthSeen) {
      const t = this.truth.get(key);
      if (t) this.pairTruth(kind, stream, r, t, ms);
      else this.waiting.set(kind + key, { rel: r });
      return;
    }
    // difference mode: raw vs filtered of the same stamp, and each stream's own Accel
    const other = this.lastOf[kind === "raw" ? "filtered" : "raw"].get(key);
    if (other) this.mpjpe.diff.add(meanDist(r, other), ms);
    this.lastOf[kind].set(key, r);
    this.pushAccel(kind, stream, header.seq, r, null, ms);
  }

  pairTruth(kind, stream, r, t, ms) {
    this.mpjpe[kind].add(meanDist(r, t.rel), ms);
    this.pushAccel(kind, stream, t.seq, r, t.rel, ms);
  }

  pushAccel(kind, stream, seq, e, g, ms) {
    const hk = kind + "|" + stream;
    const h = this.history.get(hk) || [];
    if (h.length === 2 && h[0].seq + 1 === h[1].seq && h[1].seq + 1 === seq)
      this.accel[kind].add(meanAccel(h[0].e, h[1].e, e, h[0].g, h[1].g, g), ms);
    h.push({ seq, e, g });
    if (h.length > 2) h.shift();
    this.history.set(hk, h);
    if (this.history.size > 64) this.history.delete(this.history.keys().next().value);
  }
}
