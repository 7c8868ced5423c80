// live.js — quamo's built-in live page: connects over the Foxglove WebSocket protocol to the
// server that served it, draws the raw, filtered (and truth, when present) SMPL-24 skeletons
// with three.js, the retargeter's joint angles against the robot's limits, and the live
// figures. window.quamoLive exposes the counters (tests read them).
//
// Query parameters: ws=URL (default: this page's host and port), raw=, filtered=, truth=
// (topics; default pose/raw, pose/filtered, pose/truth).
import * as THREE from "three";
import { FoxgloveClient } from "./foxglove.js";
import { decodeBodyPose, decodeRobotJointCommand } from "./wire.js";
import { fk, JOINTS, PARENTS } from "./smpl.js";
import { LiveMetrics } from "./metrics.js";
import { RobotBars } from "./robot.js";

const q = new URLSearchParams(location.search);
const topics = {
  raw: q.get("raw") || "pose/raw",
  filtered: q.get("filtered") || "pose/filtered",
  truth: q.get("truth") || "pose/truth",
};
const wsUrl = q.get("ws") || `${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/`;
const STYLE = {
  raw: { color: 0xff8a3d, radius: 0.022, opacity: 1 },
  filtered: { color: 0x38d3f5, radius: 0.026, opacity: 1 },
  truth: { color: 0x9aa3ad, radius: 0.018, opacity: 0.45 },
};
const STALE_MS = 2000;
const MAX_SKELETONS = 12;

const live = (window.quamoLive = {
  connected: false, frames: 0, robotFrames: 0, rendered: 0, decodeErrors: 0, lastError: "",
  topics: {}, lastStamp: {}, mode: "difference",
});

// --- the scene ---------------------------------------------------------------------------
const view = document.getElementById("view");
const renderer = new THREE.WebGLRenderer({ antialias: true });
renderer.setPixelRatio(window.devicePixelRatio);
view.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x15181d);
scene.add(new THREE.HemisphereLight(0xffffff, 0x30343a, 2.2));
const sun = new THREE.DirectionalLight(0xffffff, 1.2);
sun.position.set(2, 4, 3);
scene.add(sun);
const grid = new THREE.GridHelper(10, 20, 0x3a424d, 0x262c34);
scene.add(grid);
const camera = new THREE.PerspectiveCamera(40, 1, 0.05, 100);
const orbit = { az: 0.5, el: 0.2, dist: 3.0, target: new THREE.Vector3(0, 0.9, 0), floor: 0, init: false };

function resize() {
  const w = view.clientWidth, h = view.clientHeight;
  renderer.setSize(w, h, false);
  camera.aspect = w / Math.max(h, 1);
  camera.updateProjectionMatrix();
}
new ResizeObserver(resize).observe(view);
resize();

// drag to orbit, wheel to zoom
let drag = null;
renderer.domElement.addEventListener("pointerdown", (e) => (drag = { x: e.clientX, y: e.clientY }));
window.addEventListener("pointerup", () => (drag = null));
window.addEventListener("pointermove", (e) => {
  if (!drag) return;
  orbit.az -= (e.clientX - drag.x) * 0.008;
  orbit.el = Math.min(1.4, Math.max(-0.3, orbit.el + (e.clientY - drag.y) * 0.008));
  drag = { x: e.clientX, y: e.clientY };
});
renderer.domElement.addEventListener("wheel", (e) => {
  orbit.dist = Math.min(20, Math.max(0.8, orbit.dist * Math.exp(e.deltaY * 0.001)));
  e.preventDefault();
}, { passive: false });

// --- skeletons: joints as instanced spheres, bones as instanced cylinders ----------------
const sphere = new THREE.SphereGeometry(1, 14, 10);
const cylinder = new THREE.CylinderGeometry(1, 1, 1, 10);
const BONES = PARENTS.map((p, j) => [p, j]).filter(([p]) => p >= 0);
const tmp = { m: new THREE.Matrix4(), a: new THREE.Vector3(), b: new THREE.Vector3(),
  d: new THREE.Vector3(), q: new THREE.Quaternion(), s: new THREE.Vector3(), up: new THREE.Vector3(0, 1, 0) };

class Skeleton {
  constructor(style) {
    const mat = new THREE.MeshLambertMaterial({ color: style.color, transparent: style.opacity < 1,
      opacity: style.opacity, depthWrite: style.opacity >= 1 });
    this.r = style.radius;
    this.joints = new THREE.InstancedMesh(sphere, mat, JOINTS);
    this.bones = new THREE.InstancedMesh(cylinder, mat, BONES.length);
    scene.add(this.joints, this.bones);
    this.seen = 0;
  }
  set(pos) {
    const { m, a, b, d, q, s, up } = tmp;
    for (let j = 0; j < JOINTS; j++) {
      m.makeScale(this.r, this.r, this.r).setPosition(pos[3 * j], pos[3 * j + 1], pos[3 * j + 2]);
      this.joints.setMatrixAt(j, m);
    }
    BONES.forEach(([p, j], i) => {
      a.fromArray(pos, 3 * p), b.fromArray(pos, 3 * j);
      d.subVectors(b, a);
      const len = d.length();
      q.setFromUnitVectors(up, len > 1e-9 ? d.divideScalar(len) : up);
      s.set(this.r * 0.45, len, this.r * 0.45);
      m.compose(a.add(b).multiplyScalar(0.5), q, s);
      this.bones.setMatrixAt(i, m);
    });
    this.joints.instanceMatrix.needsUpdate = true;
    this.bones.instanceMatrix.needsUpdate = true;
    this.seen = performance.now();
    this.pos = pos;
  }
  dispose() {
    scene.remove(this.joints, this.bones);
    this.joints.dispose(), this.bones.dispose();
  }
}

const skeletons = new Map(); // kind|source|track -> Skeleton
function skeletonFor(kind, h) {
  const key = `${kind}|${h.source}|${h.trackId}`;
  let s = skeletons.get(key);
  if (!s && skeletons.size < MAX_SKELETONS) skeletons.set(key, (s = new Skeleton(STYLE[kind])));
  return s;
}

// --- messages ------------------------------------------------------------------------------
let metrics = new LiveMetrics();
live.reset = () => (metrics = new LiveMetrics()); // the figures start again (tests)
// the means over the frames stamped from fromMs to toMs (ms since the epoch) since the page
// loaded or reset(): a test's window in the streams' own time, whenever its question arrives
live.between = (fromMs, toMs) => metrics.figures((r) => r.between(fromMs, toMs));
const bars = new RobotBars(document.getElementById("robot"));
const arrivals = new Map(); // topic -> {t: recent message timestamps (ms), last: arrival (ms)}
const kindOf = new Map(Object.entries(topics).map(([k, t]) => [t, k]));

// The rate counts the messageData timestamps of the last 2 s (the server's clock: a page that
// stalls for a moment and then takes a burst does not see a higher rate); a server that sends
// no timestamps (0) falls back to the arrival times here.
function note(topic, tsNs) {
  live.topics[topic] = (live.topics[topic] || 0) + 1;
  const now = performance.now(), t = tsNs > 0n ? Number(tsNs / 1000n) / 1000 : now;
  const a = arrivals.get(topic) || { t: [], last: 0 };
  a.t.push(t);
  while (a.t.length && a.t[0] < t - 2000) a.t.shift();
  a.last = now;
  arrivals.set(topic, a);
}

function rateOf(topic) {
  const a = arrivals.get(topic);
  if (!a || a.t.length < 2 || performance.now() - a.last > 3000) return 0; // stopped
  const span = a.t[a.t.length - 1] - a.t[0];
  return span > 0 ? (a.t.length - 1) / (span / 1000) : 0;
}

function onMessage(ch, payload, tsNs) {
  note(ch.topic, tsNs);
  try {
    if (ch.schemaName === "quamo.BodyPose") {
      const m = decodeBodyPose(payload);
      const kind = kindOf.get(ch.topic);
      const pos = fk(m.rotations, m.root);
      metrics.add(kind, m.header, pos);
      live.lastStamp[ch.topic] = Number(m.header.stampNs / 1000000n); // ms
      const s = skeletonFor(kind, m.header);
      if (s) s.set(pos);
      live.frames++;
    } else {
      bars.update(decodeRobotJointCommand(payload));
      live.robotFrames++;
    }
  } catch (e) {
    live.decodeErrors++;
    live.lastError = `${ch.topic}: ${e.message}`;
  }
}

const client = new FoxgloveClient(wsUrl, {
  wants: (ch) => ch.encoding === "protobuf" &&
    ((ch.schemaName === "quamo.BodyPose" && kindOf.has(ch.topic)) ||
     (ch.schemaName === "quamo.RobotJointCommand" && ch.topic.startsWith("robot/"))),
  onMessage,
  onState: (text) => {
    const el = document.getElementById("state");
    el.textContent = text;
    el.className = client && client.connected ? "ok" : "bad";
  },
});

// --- the panel -----------------------------------------------------------------------------
const fmt = (x) => (Number.isFinite(x) ? x.toFixed(1) : "–");
function panel() {
  live.connected = client.connected;
  live.mode = metrics.mode;
  live.figures = metrics.figures((r) => r.mean());
  // topic names come from whoever publishes: text nodes only, never HTML
  const body = document.querySelector("#streams tbody");
  body.replaceChildren(...Object.entries(live.topics).sort().map(([topic, n]) => {
    const tr = document.createElement("tr");
    tr.className = kindOf.get(topic) || "";
    for (const text of [topic, rateOf(topic).toFixed(1), String(n)])
      tr.appendChild(document.createElement("td")).textContent = text;
    return tr;
  }));
  const truth = metrics.mode === "truth";
  document.getElementById("mode").textContent = truth
    ? `vs ${topics.truth}, last 120 frames`
    : `no ${topics.truth}: MPJPE = raw↔filtered distance, Accel without truth`;
  document.getElementById("mpjpe-raw").textContent = fmt(truth ? metrics.mpjpe.raw.mean() : metrics.mpjpe.diff.mean());
  document.getElementById("mpjpe-filtered").textContent = truth ? fmt(metrics.mpjpe.filtered.mean()) : "";
  document.getElementById("accel-raw").textContent = fmt(metrics.accel.raw.mean());
  document.getElementById("accel-filtered").textContent = fmt(metrics.accel.filtered.mean());
  const errs = [];
  if (live.decodeErrors) errs.push(`${live.decodeErrors} messages not decoded (last: ${live.lastError})`);
  if (client.protocolErrors) errs.push(`${client.protocolErrors} protocol errors (last: ${client.lastProtocolError})`);
  document.getElementById("errors").textContent = errs.join("; ");
}
setInterval(panel, 250);

// --- the loop: follow the first live skeleton, drop stale ones, draw ------------------------
let lastFrame = 0;
function frame() {
  const now = performance.now();
  // follow with a 0.3 s time constant, whatever the frame rate (software WebGL may draw a few
  // frames a second); the first skeleton seen is jumped to
  const k = orbit.init ? 1 - Math.exp(-Math.min(now - lastFrame, 1000) / 300) : 1;
  lastFrame = now;
  // a skeleton goes when others were updated STALE_MS after it (a track that ended), not when
  // the whole page was busy for a while (a stall must not blank the view)
  let newest = 0, lead = null;
  for (const s of skeletons.values()) newest = Math.max(newest, s.seen);
  for (const [key, s] of skeletons) {
    if (newest - s.seen > STALE_MS) {
      s.dispose(), skeletons.delete(key);
      continue;
    }
    const filtered = key.startsWith("filtered|");
    if (!lead || (filtered && !lead.filtered)) lead = { s, filtered };
  }
  if (lead) {
    const p = lead.s.pos;
    let low = Infinity;
    for (let j = 0; j < JOINTS; j++) low = Math.min(low, p[3 * j + 1]);
    orbit.target.x += (p[0] - orbit.target.x) * k;
    orbit.target.z += (p[2] - orbit.target.z) * k;
    orbit.target.y += (p[1] + 0.1 - orbit.target.y) * k;
    orbit.floor += (low - 0.03 - orbit.floor) * k;
    orbit.init = true;
  }
  grid.position.set(Math.round(orbit.target.x * 2) / 2, orbit.floor, Math.round(orbit.target.z * 2) / 2);
  const { az, el, dist, target } = orbit;
  camera.position.set(target.x + dist * Math.cos(el) * Math.sin(az), target.y + dist * Math.sin(el),
                      target.z + dist * Math.cos(el) * Math.cos(az));
  camera.lookAt(target);
  renderer.render(scene, camera);
  live.rendered++;
  requestAnimationFrame(frame);
}
requestAnimationFrame(frame);
