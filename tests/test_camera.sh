#!/usr/bin/env bash
# quamo-camera end to end: the shared Y4M published with --fast and decoded by an independent
# Python consumer (python3-zmq, python3-protobuf, message classes from the embedded descriptor
# set): 60 frames of 288x288 rgb8, pixels equal to BT.601 computed in Python from the file's
# own bytes, stamps exactly 1/30 s apart, the trace hop, seq and a status heartbeat. Then an
# MP4 in real time (achieved fps printed, only a gross failure asserted) and the refusals:
# each one line, no hang. Skips (77) without the shared media or the Python modules.
set -euo pipefail
PY=/usr/bin/python3
BIN=${QUAMO_BIN:?QUAMO_BIN not set}
SRC=${QUAMO_SOURCE_DIR:?QUAMO_SOURCE_DIR not set}
MEDIA=${QUAMO_DATA:-$SRC/../shared/data}/media
if ! $PY -c 'import zmq, google.protobuf' 2>/dev/null; then
  echo "SKIP: $PY lacks python3-zmq / python3-protobuf"; exit 77
fi
[ -f "$MEDIA/video/pose_1_288x288_60f.y4m" ] || { echo "SKIP: no shared media at $MEDIA"; exit 77; }
. "$SRC/tests/lib.sh"
quamo_test_tmp camera
"$BIN/quamo-echo" --descriptors > "$tmp/quamo.fds"

# consumer: writes one JSON line per image (and per status) received
cat > "$tmp/consume.py" <<'PYEOF'
import hashlib, json, sys, time, zmq
sys.path.insert(0, sys.argv[4])
import quamo_wire
ep, count, fds = sys.argv[1], int(sys.argv[2]), sys.argv[3]
y4m = sys.argv[5] if len(sys.argv) > 5 else ""
wire = quamo_wire.Wire(fds)
ctx = zmq.Context()
s = ctx.socket(zmq.SUB)
s.setsockopt(zmq.RCVHWM, 0)
s.connect(ep)
s.setsockopt(zmq.SUBSCRIBE, b"image/")
s.setsockopt(zmq.SUBSCRIBE, b"status/")
frames = None
if y4m:  # the file's planes, parsed here independently of the C reader
    raw = open(y4m, "rb").read()
    head, rest = raw.split(b"\n", 1)
    f = {t[0:1]: t[1:] for t in head.split()[1:]}
    W, H = int(f[b"W"]), int(f[b"H"])
    size = W * H * 3 // 2
    frames = []
    while rest.startswith(b"FRAME"):
        rest = rest.split(b"\n", 1)[1]
        frames.append(rest[:size]); rest = rest[size:]
def rgb601(Y, U, V):
    c, d, e = 298 * (Y - 16) + 128, U - 128, V - 128
    return [min(255, max(0, v) >> 8) for v in (c + 409 * e, c - 100 * d - 208 * e, c + 516 * d)]
n, deadline = 0, time.time() + 60
while n < count and time.time() < deadline:
    if not s.poll(1000): continue
    topic, payload = s.recv_multipart()
    topic = topic.decode()
    recv = time.time_ns()
    if topic.startswith("status/"):
        m = wire.NodeStatus.FromString(payload)
        print(json.dumps({"topic": topic, "node": m.node, "state": m.state}), flush=True)
        continue
    m = wire.Image.FromString(payload)
    h = m.header
    out = {"topic": topic, "w": m.width, "h": m.height, "step": m.step, "enc": m.encoding,
           "len": len(m.data), "frame_id": m.frame_id, "seq": h.seq, "source": h.source,
           "stamp": h.stamp_ns, "recv": recv,
           "hops": [[t.node, t.recv_ns, t.send_ns] for t in h.trace]}
    if frames is not None and h.seq < len(frames):
        p, W = frames[h.seq], m.width
        bad = 0
        for (x, y) in [(0, 0), (143, 100), (287, 287), (17, 250), (200, 31)]:
            Y, U = p[y * W + x], p[W * W + (y // 2) * (W // 2) + x // 2]
            V = p[W * W * 5 // 4 + (y // 2) * (W // 2) + x // 2]
            got = list(m.data[3 * (y * W + x): 3 * (y * W + x) + 3])
            bad += got != rgb601(Y, U, V)
        out["pixels_bad"] = bad
    print(json.dumps(out), flush=True)
    n += 1
PYEOF

# --- 1. the Y4M, --fast: 60 frames, every field checked ---
ep="ipc://$tmp/cam"
timeout -k 10 60 $PY "$tmp/consume.py" "$ep" 60 "$tmp/quamo.fds" "$SRC/examples/python" \
  "$MEDIA/video/pose_1_288x288_60f.y4m" > "$tmp/y4m.out" 2> "$tmp/y4m.pyerr" &
cons=$!; pids+=($cons)
timeout -k 10 60 "$BIN/quamo-camera" --pub "@$ep" --source "$MEDIA/video/pose_1_288x288_60f.y4m" \
  --fast --name cam --hwm 0 --start-delay 1 2> "$tmp/y4m.err" \
  || fail "quamo-camera (y4m) exited $?: $(cat "$tmp/y4m.err")"
wait "$cons" || fail "consumer: $(cat "$tmp/y4m.pyerr")"
cat "$tmp/y4m.err"
$PY - "$tmp/y4m.out" <<'PYEOF' || fail "y4m stream"
import json, sys
lines = [json.loads(l) for l in open(sys.argv[1])]
imgs = [l for l in lines if l["topic"] == "image/cam"]
assert len(imgs) == 60, "expected 60 images, got %d" % len(imgs)
assert any(l["topic"] == "status/cam" and l["node"] == "cam" for l in lines), "no status/cam"
t0 = imgs[0]["stamp"]
for i, m in enumerate(imgs):
    assert (m["w"], m["h"], m["step"], m["enc"], m["len"]) == (288, 288, 864, "rgb8", 288 * 864), m
    assert m["seq"] == i and m["source"] == "cam" and m["frame_id"] == "cam", m
    assert abs(m["stamp"] - t0 - round(i * 1e9 / 30)) <= 1, (i, m["stamp"] - t0)
    assert len(m["hops"]) == 1 and m["hops"][0][0] == "cam" and m["hops"][0][1] == m["stamp"], m["hops"]
    assert m["hops"][0][2] > 0, m["hops"]
    assert m["pixels_bad"] == 0, (i, m["pixels_bad"])
print("y4m --fast: 60 frames 288x288 rgb8, stamps 1/30 s apart, hop present, pixels = BT.601")
PYEOF

# --- 2. an MP4 in real time, scaled: pacing measured, only gross failure asserted ---
timeout -k 10 60 $PY "$tmp/consume.py" "$ep" 45 "$tmp/quamo.fds" "$SRC/examples/python" \
  > "$tmp/mp4.out" 2> "$tmp/mp4.pyerr" &
cons=$!; pids+=($cons)
timeout -k 10 60 "$BIN/quamo-camera" --pub "@$ep" --source "$MEDIA/video/pose_1.mp4" --size 288x288 \
  --count 45 --name cam --start-delay 1 2> "$tmp/mp4.err" \
  || fail "quamo-camera (mp4) exited $?: $(cat "$tmp/mp4.err")"
wait "$cons" || fail "consumer: $(cat "$tmp/mp4.pyerr")"
cat "$tmp/mp4.err"
$PY - "$tmp/mp4.out" <<'PYEOF' || fail "mp4 real time"
import json, sys
imgs = [json.loads(l) for l in open(sys.argv[1])]
imgs = [m for m in imgs if m["topic"] == "image/cam"]
assert len(imgs) >= 40, "expected about 45 images, got %d" % len(imgs)
span = (imgs[-1]["recv"] - imgs[0]["recv"]) / 1e9
fps = (imgs[-1]["seq"] - imgs[0]["seq"]) / span if span > 0 else 0
print("mp4 real time: %d frames received over %.2f s: %.1f fps at the consumer (file: 30)" % (len(imgs), span, fps))
assert 10 < fps < 60, "pacing grossly off: %.1f fps" % fps
for a, b in zip(imgs, imgs[1:]):
    assert b["stamp"] > a["stamp"], "stamps not increasing"
    assert (b["w"], b["h"]) == (288, 288)
PYEOF

# --- 3. refusals: one line each, exit 1 (2 for bad arguments), no hang ---
refuse() { # expected-rc what args...
  local want=$1 what=$2; shift 2
  set +e
  timeout -k 10 20 "$BIN/quamo-camera" "$@" > "$tmp/r.out" 2> "$tmp/r.err"
  local rc=$?
  set -e
  [ "$rc" = "$want" ] || fail "$what: exit $rc, expected $want: $(cat "$tmp/r.err")"
  [ "$(wc -l < "$tmp/r.err")" = 1 ] || fail "$what: expected one line, got: $(cat "$tmp/r.err")"
  echo "refused ($what): $(cat "$tmp/r.err")"
}
mkfifo "$tmp/fifo.y4m"
refuse 1 "a FIFO" --pub "@$ep" --source "$tmp/fifo.y4m"
mkdir "$tmp/empty"
refuse 1 "an empty folder" --pub "@$ep" --source "$tmp/empty"
printf 'YUV4MPEG2 W288 H0 F30:1\nFRAME\n' > "$tmp/bad.y4m"
refuse 1 "a bad Y4M header" --pub "@$ep" --source "$tmp/bad.y4m"
printf 'YUV4MPEG2 W8192 H8192 F30:1\n' > "$tmp/huge.y4m"
refuse 1 "an absurd Y4M size" --pub "@$ep" --source "$tmp/huge.y4m"
refuse 2 "an absurd --size" --pub "@$ep" --source pattern --size 99999x2
refuse 1 "a frame above the max payload" --pub "@$ep" --source "$MEDIA/video/pose_squats.mp4"
refuse 1 "no camera" --list
refuse 1 "no camera" --pub "@$ep" --source libcamera
refuse 1 "--fast on a camera" --pub "@$ep" --source libcamera:x --fast
refuse 2 "--list with --pub" --list --pub "@$ep"

# --- 4. a folder with corrupt images: the good ones published, each bad one a line ---
mkdir "$tmp/imgs"
cp "$MEDIA/images/tfjs_pose.jpg" "$tmp/imgs/a.jpg"
head -c 20000 "$MEDIA/images/mmpose_coco_000000000785.jpg" > "$tmp/imgs/b.jpg"
printf 'not a png' > "$tmp/imgs/c.png"
timeout -k 10 30 "$BIN/quamo-camera" --pub "@$ep" --source "$tmp/imgs" --fast --start-delay 0 \
  --max-payload 4000000 \
  2> "$tmp/imgs.err" || fail "folder run: $(cat "$tmp/imgs.err")"
grep -q "1 frames published.* 2 skipped" "$tmp/imgs.err" || fail "folder: $(cat "$tmp/imgs.err")"
grep -q "skipped: .*b.jpg: JPEG" "$tmp/imgs.err" || fail "folder: no reason for b.jpg: $(cat "$tmp/imgs.err")"
echo "folder: $(tail -1 "$tmp/imgs.err")"
echo PASS
