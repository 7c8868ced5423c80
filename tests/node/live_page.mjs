// Opens quamo's live page in headless Chromium (Debian's /usr/bin/chromium, driven by
// playwright-core) and checks that it works as a user would see it: the page connects, receives
// frames (window.quamoLive.frames grows), and two screenshots of the 3D view taken 0.5 s apart
// differ in the skeletons' pixels — more than --min-changed pixels, fewer than half the view
// (the whole view changing would be a camera jump or a blank frame, not a moving skeleton).
//
//   node live_page.mjs URL [--min-frames N] [--min-changed N] [--expect-robot]
//        [--expect-mode truth|difference] [--expect-hz HZ] [--shot FILE.png] [--chromium PATH]
// --expect-hz: every pose/ topic's rate shown within 25 % of HZ. --also-difference: a second
// tab with ?truth=none (no truth topic) shows the raw-vs-filtered figures ("difference" mode).
// --compare BIN --compare-sub URL [--window S]: BIN (quamo-compare) runs on URL for S s
// (default 10); over the frames it paired (their stamps, from its JSON) the page's MPJPE and
// Accel (window.quamoLive.between()) must be within 5 % (MPJPE) and 15 % (Accel) of
// quamo-compare's summary: same streams, same frames, same definitions; what may differ is the
// frames the page lost to the bridge's queue while it was busy drawing.
// --shot writes a screenshot of the whole page. Prints one line per check and
// "N passed, N failed"; exits 1 on any failure, 2 on bad arguments.
import { chromium } from "playwright-core";
import { readFileSync } from "node:fs";
import { spawn } from "node:child_process";
import { tmpdir } from "node:os";
import path from "node:path";

const argv = process.argv.slice(2);
const opt = { url: argv[0], minFrames: 30, minChanged: 150, robot: false, mode: null, shot: null,
  chromium: "/usr/bin/chromium" };
for (let i = 1; i < argv.length; i++) {
  const a = argv[i];
  if (a === "--min-frames") opt.minFrames = Number(argv[++i]);
  else if (a === "--min-changed") opt.minChanged = Number(argv[++i]);
  else if (a === "--expect-robot") opt.robot = true;
  else if (a === "--expect-hz") opt.hz = Number(argv[++i]);
  else if (a === "--also-difference") opt.difference = true;
  else if (a === "--compare") opt.compare = argv[++i];
  else if (a === "--compare-sub") opt.compareSub = argv[++i];
  else if (a === "--window") opt.window = Number(argv[++i]);
  else if (a === "--expect-mode") opt.mode = argv[++i];
  else if (a === "--shot") opt.shot = argv[++i];
  else if (a === "--chromium") opt.chromium = argv[++i];
  else {
    console.error(`live_page.mjs: unknown argument ${a}`);
    process.exit(2);
  }
}
if (!opt.url) {
  console.error("live_page.mjs: give the page's URL");
  process.exit(2);
}

let pass = 0, fail = 0;

async function compareWindow(page) {
  const w = opt.window || 10, json = path.join(tmpdir(), `live_page_compare_${process.pid}.json`);
  // The two windows are the same frames: quamo-compare writes the first and last stamps it
  // paired with the truth (per kind), and the page gives its means over the frames stamped in
  // that span. Reading either end by the clock did not hold: under a sanitizer the tool's
  // start-up took seconds, its exit came 1.6 s after its last frame (the page then counted
  // 100 frames more), and on a loaded machine a question took 0.35 s to reach the page, which
  // was still drawing a backlog, while the tool itself fell behind the stream.
  await page.evaluate(() => window.quamoLive.reset());
  const child = spawn(opt.compare, ["--sub", opt.compareSub, "--duration", String(w), "--json", json],
    { stdio: ["ignore", "ignore", "inherit"] });
  const code = await new Promise((res) => child.on("exit", (c) => res(c)));
  let c = null;
  try {
    c = JSON.parse(readFileSync(json, "utf8"));
  } catch { /* reported below */ }
  check(code === 0 && c, `quamo-compare ran ${w} s beside the page (exit ${code})`);
  if (!c) return;
  const span = (ns) => ns.map((x) => Number(BigInt(x) / 1000000n));
  const r = span(c.raw_paired_stamps_ns), f = span(c.filtered_paired_stamps_ns);
  check(r[0] > 0 && f[0] > 0, `quamo-compare paired frames with the truth (raw ${r}, filtered ${f} ms)`);
  const p = await page.evaluate(([r, f]) => ({ raw: window.quamoLive.between(r[0], r[1]),
                                               filtered: window.quamoLive.between(f[0], f[1]) }), [r, f]);
  // the same span: the page may have lost frames, it cannot have more
  check(p.raw.mpjpe.raw.count <= c.raw_frames,
    `the page counts no more frames in the span than quamo-compare: ${p.raw.mpjpe.raw.count} raw frames against ${c.raw_frames}`);
  for (const [name, pg, n, cmp, tol] of [
    ["raw MPJPE", p.raw.mpjpe.raw.mean, p.raw.mpjpe.raw.count, c.raw_mpjpe_mm, 0.05],
    ["filtered MPJPE", p.filtered.mpjpe.filtered.mean, p.filtered.mpjpe.filtered.count, c.filtered_mpjpe_mm, 0.05],
    ["raw Accel", p.raw.accel.raw.mean, p.raw.accel.raw.count, c.raw_accel_mm_f2, 0.15],
    ["filtered Accel", p.filtered.accel.filtered.mean, p.filtered.accel.filtered.count, c.filtered_accel_mm_f2, 0.15]])
    check(Number.isFinite(pg) && Math.abs(pg - cmp) <= tol * cmp,
      `${name}: page ${Number(pg).toFixed(2)} (${n} frames), quamo-compare ${cmp.toFixed(2)} (${c.raw_frames} frames), within ${tol * 100} %`);
}
function check(ok, what) {
  console.log(`${ok ? "ok  " : "FAIL"} ${what}`);
  ok ? pass++ : fail++;
}

// SwiftShader: WebGL in software, as on a machine without a GPU.
const browser = await chromium.launch({ executablePath: opt.chromium,
  args: ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"] });
try {
  const page = await browser.newPage({ viewport: { width: 1100, height: 620 } });
  const errors = [];
  page.on("pageerror", (e) => errors.push(e.message));
  page.on("console", (m) => m.type() === "error" && !/\/robot\/[^/]+\.urdf$/.test(m.location().url || "") &&
    errors.push(m.text()));
  await page.goto(opt.url, { waitUntil: "load", timeout: 60000 });
  const live = () => page.evaluate(() => ({ ...window.quamoLive }));

  try {
    await page.waitForFunction((n) => window.quamoLive && window.quamoLive.frames >= n, opt.minFrames,
      { timeout: 60000, polling: 100 });
  } catch { /* reported below */ }
  let s = await live().catch(() => ({}));
  check(s.connected === true, `page connected over the WebSocket (${JSON.stringify(s.topics || {})})`);
  check(s.frames >= opt.minFrames, `page received ${s.frames} pose frames (at least ${opt.minFrames})`);
  check(s.decodeErrors === 0, `no message failed to decode (${s.decodeErrors}${s.lastError ? ": " + s.lastError : ""})`);

  // let the panel and the camera settle, then two shots of the 3D view 0.5 s apart
  await page.waitForTimeout(1500);
  const view = page.locator("#view canvas");
  const a = await view.screenshot();
  const framesA = (await live()).frames;
  await page.waitForTimeout(500);
  const b = await view.screenshot();
  const framesB = (await live()).frames;
  check(framesB > framesA, `frames kept arriving between the shots (${framesA} -> ${framesB})`);

  // compare the two PNGs pixel by pixel in the page itself (no image package needed)
  const diff = await page.evaluate(async ([pa, pb]) => {
    const load = async (b64) => createImageBitmap(await (await fetch(`data:image/png;base64,${b64}`)).blob());
    const [ia, ib] = [await load(pa), await load(pb)];
    const px = (img) => {
      const c = new OffscreenCanvas(img.width, img.height).getContext("2d");
      c.drawImage(img, 0, 0);
      return c.getImageData(0, 0, img.width, img.height).data;
    };
    const da = px(ia), db = px(ib);
    let changed = 0, lit = 0;
    for (let i = 0; i < da.length; i += 4) {
      const d = Math.max(Math.abs(da[i] - db[i]), Math.abs(da[i + 1] - db[i + 1]), Math.abs(da[i + 2] - db[i + 2]));
      if (d > 24) changed++;
      // a pixel far from the background colour (#15181d) in shot b: skeleton or grid
      if (Math.abs(db[i] - 0x15) + Math.abs(db[i + 1] - 0x18) + Math.abs(db[i + 2] - 0x1d) > 60) lit++;
    }
    return { changed, lit, total: da.length / 4, w: ia.width, h: ia.height };
  }, [a.toString("base64"), b.toString("base64")]);
  check(diff.lit > opt.minChanged, `the view shows something besides the background (${diff.lit} of ${diff.total} pixels)`);
  check(diff.changed >= opt.minChanged,
    `the skeleton moved: ${diff.changed} pixels changed in 0.5 s (${diff.w}x${diff.h}, at least ${opt.minChanged})`);
  check(diff.changed < diff.total / 2, `not the whole view changed (${diff.changed} < ${diff.total / 2})`);

  await page.waitForTimeout(600); // the panel refreshes every 250 ms
  s = await live();
  if (opt.mode) check(s.mode === opt.mode, `figures computed in ${s.mode} mode (expected ${opt.mode})`);
  const figures = await page.evaluate(() => ["mpjpe-raw", "accel-raw", "accel-filtered"].map(
    (id) => document.getElementById(id).textContent));
  check(figures.every((t) => Number.isFinite(Number(t))), `MPJPE / Accel shown: ${figures.join(", ")}`);
  const rates = await page.evaluate(() => [...document.querySelectorAll("#streams tbody tr")].map(
    (r) => `${r.cells[0].textContent}=${r.cells[1].textContent}`));
  check(rates.some((r) => Number(r.split("=")[1]) > 1), `message rates shown: ${rates.join(" ")}`);
  if (opt.hz) {
    const pose = rates.filter((r) => r.startsWith("pose/")).map((r) => Number(r.split("=")[1]));
    check(pose.length > 0 && pose.every((hz) => Math.abs(hz - opt.hz) <= 0.25 * opt.hz),
      `pose rates within 25 % of ${opt.hz} Hz`);
  }
  if (opt.robot) {
    const bars = await page.evaluate(() => ({ n: document.querySelectorAll("#bars .bar").length,
      note: document.getElementById("limits-note").textContent, robotFrames: window.quamoLive.robotFrames }));
    check(bars.n > 0 && bars.robotFrames > 0, `robot joint bars drawn (${bars.n} joints, ${bars.robotFrames} commands; ${bars.note})`);
  }
  check(errors.length === 0, `no error in the page's console${errors.length ? ": " + errors.join(" | ") : ""}`);
  if (opt.shot) await page.screenshot({ path: opt.shot });
  if (opt.compare) await compareWindow(page);
  if (opt.difference) {
    const tab = await browser.newPage({ viewport: { width: 800, height: 500 } });
    await tab.goto(new URL("?truth=none", opt.url).href, { waitUntil: "load", timeout: 60000 });
    const ok = await tab.waitForFunction(() => window.quamoLive && window.quamoLive.frames >= 120 &&
      Number.isFinite(Number(document.getElementById("mpjpe-raw").textContent)), null,
      { timeout: 60000, polling: 200 }).then(() => true, () => false);
    const d = await tab.evaluate(() => ({ mode: window.quamoLive.mode, topics: window.quamoLive.topics,
      cells: ["mpjpe-raw", "accel-raw", "accel-filtered"].map((id) => document.getElementById(id).textContent) }));
    check(ok && d.mode === "difference" && !("pose/truth" in d.topics) && d.cells.every((t) => Number.isFinite(Number(t))),
      `without a truth topic: ${d.mode} mode, raw-filtered ${d.cells[0]} mm, Accel raw ${d.cells[1]} / filtered ${d.cells[2]}`);
  }
} finally {
  await browser.close();
}
console.log(`${pass} passed, ${fail} failed`);
process.exit(fail ? 1 : 0);
