// The one C++ file of quamo: libcamera (Debian's 0.0.3 has only a C++ API) behind the C
// functions of libcamera_shim.h. No exception or libcamera type crosses the boundary; frames
// are copied out as rgb8 (BGR888 is libcamera's name for R, G, B bytes; RGB888 and YUYV are
// converted). Not exercised by the test suite: no camera is attached to the build machine.
#include "libcamera_shim.h"

#include <libcamera/libcamera.h>
#include <sys/mman.h>

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

using namespace libcamera;

namespace {

void s_set_err(char *err, size_t n, const std::string &s)
{
    if (err && n) std::snprintf(err, n, "%s", s.c_str());
}

// libcamera logs to stderr by default; the library prints nothing
void s_quiet()
{
    static bool done = false;
    if (!done) logSetTarget(LoggingTargetNone);
    done = true;
}

struct Mapped {
    void *addr = MAP_FAILED;
    size_t length = 0;
};

} // namespace

struct quamo_lc {
    std::unique_ptr<CameraManager> cm;
    std::shared_ptr<Camera> cam;
    std::unique_ptr<CameraConfiguration> config;
    std::unique_ptr<FrameBufferAllocator> alloc;
    std::vector<std::unique_ptr<Request>> requests;
    std::vector<Mapped> maps; // one per buffer, plane 0
    std::mutex lock;
    std::condition_variable ready;
    std::deque<Request *> done;
    Stream *stream = nullptr;
    PixelFormat format;
    unsigned stride = 0, w = 0, h = 0;
    bool started = false;

    void completed(Request *r)
    {
        if (r->status() == Request::RequestCancelled) return;
        std::lock_guard<std::mutex> g(lock);
        done.push_back(r);
        ready.notify_one();
    }
};

extern "C" int quamo_lc_list(char *out, size_t size, char *err, size_t err_size)
{
    if (size) out[0] = 0;
    try {
        s_quiet();
        CameraManager cm;
        if (cm.start() != 0) {
            s_set_err(err, err_size, "the camera manager did not start");
            return -1;
        }
        std::string text;
        int n = 0;
        for (const auto &cam : cm.cameras()) {
            auto model = cam->properties().get(properties::Model);
            text += cam->id() + "\t" + (model ? *model : std::string("?")) + "\n";
            n++;
        }
        cm.stop();
        if (size) std::snprintf(out, size, "%s", text.c_str());
        return n;
    } catch (const std::exception &e) {
        s_set_err(err, err_size, e.what());
        return -1;
    }
}

static bool s_configure(quamo_lc *c, uint32_t width, uint32_t height, std::string &why)
{
    c->config = c->cam->generateConfiguration({StreamRole::VideoRecording});
    if (!c->config || c->config->size() == 0) return why = "no stream configuration", false;
    StreamConfiguration &sc = c->config->at(0);
    sc.pixelFormat = formats::BGR888;
    if (width && height) sc.size = Size(width, height);
    sc.bufferCount = 4;
    if (c->config->validate() == CameraConfiguration::Invalid)
        return why = "the camera refused every configuration", false;
    if (sc.pixelFormat != formats::BGR888 && sc.pixelFormat != formats::RGB888 &&
        sc.pixelFormat != formats::YUYV)
        return why = "the camera gives " + sc.pixelFormat.toString() +
                     ": expected BGR888, RGB888 or YUYV", false;
    if (c->cam->configure(c->config.get()) != 0) return why = "configure failed", false;
    c->stream = sc.stream();
    c->format = sc.pixelFormat;
    c->stride = sc.stride;
    c->w = sc.size.width;
    c->h = sc.size.height;
    return true;
}

static bool s_buffers(quamo_lc *c, std::string &why)
{
    c->alloc = std::make_unique<FrameBufferAllocator>(c->cam);
    if (c->alloc->allocate(c->stream) < 0) return why = "cannot allocate buffers", false;
    for (const auto &buf : c->alloc->buffers(c->stream)) {
        std::unique_ptr<Request> r = c->cam->createRequest(c->requests.size());
        if (!r || r->addBuffer(c->stream, buf.get()) != 0)
            return why = "cannot make a request", false;
        const FrameBuffer::Plane &p = buf->planes()[0];
        Mapped m;
        m.length = p.offset + p.length;
        m.addr = mmap(nullptr, m.length, PROT_READ, MAP_SHARED, p.fd.get(), 0);
        if (m.addr == MAP_FAILED) return why = "cannot map a buffer", false;
        c->maps.push_back(m);
        c->requests.push_back(std::move(r));
    }
    return true;
}

extern "C" quamo_lc *quamo_lc_open(const char *id, uint32_t width, uint32_t height, double fps,
                                   uint32_t *w, uint32_t *h, char *err, size_t err_size)
{
    auto c = std::make_unique<quamo_lc>();
    std::string why;
    try {
        s_quiet();
        c->cm = std::make_unique<CameraManager>();
        if (c->cm->start() != 0) return s_set_err(err, err_size, "the camera manager did not start"), nullptr;
        if (c->cm->cameras().empty()) return s_set_err(err, err_size, "no camera found"), nullptr;
        c->cam = id && id[0] ? c->cm->get(id) : c->cm->cameras()[0];
        if (!c->cam) return s_set_err(err, err_size, std::string("no camera with id ") + id), nullptr;
        if (c->cam->acquire() != 0) return s_set_err(err, err_size, "camera busy"), nullptr;
        if (!s_configure(c.get(), width, height, why) || !s_buffers(c.get(), why))
            return s_set_err(err, err_size, why), quamo_lc_close(c.release()), nullptr;
        c->cam->requestCompleted.connect(c.get(), &quamo_lc::completed);
        ControlList controls;
        if (fps > 0) {
            int64_t us = (int64_t)(1e6 / fps);
            controls.set(controls::FrameDurationLimits, Span<const int64_t, 2>({us, us}));
        }
        if (c->cam->start(&controls) != 0)
            return s_set_err(err, err_size, "start failed"), quamo_lc_close(c.release()), nullptr;
        c->started = true;
        for (auto &r : c->requests) c->cam->queueRequest(r.get());
    } catch (const std::exception &e) {
        s_set_err(err, err_size, e.what());
        return nullptr;
    }
    *w = c->w;
    *h = c->h;
    return c.release();
}

static void s_copy(const quamo_lc *c, const uint8_t *src, uint8_t *rgb)
{
    for (unsigned y = 0; y < c->h; y++) {
        const uint8_t *in = src + (size_t)y * c->stride;
        uint8_t *out = rgb + (size_t)y * c->w * 3;
        if (c->format == formats::BGR888) {
            std::memcpy(out, in, (size_t)c->w * 3);
        } else if (c->format == formats::RGB888) {
            for (unsigned x = 0; x < c->w; x++) {
                out[3 * x] = in[3 * x + 2];
                out[3 * x + 1] = in[3 * x + 1];
                out[3 * x + 2] = in[3 * x];
            }
        } else { // YUYV, BT.601 limited range as quamo_yuv601_to_rgb
            for (unsigned x = 0; x < c->w; x++) {
                int Y = in[2 * x], u = in[(2 * x & ~3u) + 1] - 128, v = in[(2 * x & ~3u) + 3] - 128;
                int k = 298 * (Y - 16) + 128;
                int px[3] = {k + 409 * v, k - 100 * u - 208 * v, k + 516 * u};
                for (int i = 0; i < 3; i++)
                    out[3 * x + i] = (uint8_t)(px[i] < 0 ? 0 : px[i] >= 65280 ? 255 : px[i] >> 8);
            }
        }
    }
}

extern "C" int quamo_lc_next(quamo_lc *c, uint8_t *rgb, size_t capacity, int64_t *stamp_ns,
                             int timeout_ms, char *err, size_t err_size)
{
    if (capacity < (size_t)c->w * c->h * 3) return s_set_err(err, err_size, "buffer too small"), -1;
    Request *r = nullptr;
    {
        std::unique_lock<std::mutex> g(c->lock);
        if (!c->ready.wait_for(g, std::chrono::milliseconds(timeout_ms),
                               [c] { return !c->done.empty(); }))
            return 0;
        r = c->done.front();
        c->done.pop_front();
    }
    auto ts = r->metadata().get(controls::SensorTimestamp);
    *stamp_ns = ts ? *ts : 0;
    const Mapped &m = c->maps[r->cookie()];
    const FrameBuffer::Plane &p = r->buffers().begin()->second->planes()[0];
    s_copy(c, static_cast<const uint8_t *>(m.addr) + p.offset, rgb);
    r->reuse(Request::ReuseBuffers);
    c->cam->queueRequest(r);
    return 1;
}

extern "C" void quamo_lc_close(quamo_lc *c)
{
    if (!c) return;
    try {
        if (c->started) c->cam->stop();
        for (const Mapped &m : c->maps) munmap(m.addr, m.length);
        c->requests.clear();
        c->alloc.reset();
        if (c->cam) c->cam->release();
        c->cam.reset();
        if (c->cm) c->cm->stop();
    } catch (...) {
    }
    delete c;
}
