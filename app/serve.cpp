#include "app/serve.h"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <mutex>
#include <random>
#include <thread>

#include "app/interrupt.h"
#include "render/egl_context.h"
#include "render/panel.h"
#include "sim/core/error.h"
#include "sim/core/file_io.h"

#if defined(ORILLA_WITH_HTTPLIB)
#include <httplib.h>
#endif

namespace orilla::app {

#if defined(ORILLA_WITH_HTTPLIB)

namespace {

// The page: the latest frame, polled (each request waits for a newer one), and the input on it
// posted back in batches. Coordinates go in frame pixels, whatever size the page shows it at.
const char* kPage = R"HTML(<!doctype html>
<html><head><meta charset="utf-8"><title>orilla serve</title>
<style>
 body { margin: 0; background: #1b1d22; color: #ccc; font: 13px sans-serif; }
 #bar { padding: 4px 8px; } #bar button { margin-left: 8px; }
 #frame { display: block; max-width: 100vw; max-height: calc(100vh - 28px); outline: none; cursor: crosshair; }
</style></head>
<body>
<div id="bar"><span id="state">connecting...</span><button id="take" hidden>Take control</button></div>
<canvas id="frame" tabindex="0" width="0" height="0"></canvas>
<script>
"use strict";
const canvas = document.getElementById('frame'), ctx = canvas.getContext('2d'),
      state = document.getElementById('state'), take = document.getElementById('take');
let token = null, seq = 0, pending = [], frames = 0;
const sleep = ms => new Promise(r => setTimeout(r, ms));
async function control() {
  const r = await fetch('/control' + (token ? '?token=' + token : ''), {method: 'POST'});
  if (r.ok) { token = (await r.json()).token; take.hidden = true; show('controlling'); }
  else { token = null; take.hidden = false; show('watching (another client controls)'); }
}
function show(s) { state.textContent = s; state.dataset.mode = s.split(' ')[0]; }
take.onclick = control;
async function poll() {
  for (;;) {
    try {
      const r = await fetch('/frame.jpg?after=' + seq + (token ? '&token=' + token : ''), {cache: 'no-store'});
      if (r.status === 200) {
        seq = Number(r.headers.get('X-Frame'));
        // Decoded before it is drawn: the canvas always holds a whole frame at its size. (An
        // <img> whose src is swapped reads naturalWidth 0 until the next frame decodes, about a
        // tenth of the time while the simulation plays, and the clicks in that gap were lost.)
        const frame = await createImageBitmap(await r.blob());
        if (canvas.width !== frame.width || canvas.height !== frame.height) {
          canvas.width = frame.width; canvas.height = frame.height;
        }
        ctx.drawImage(frame, 0, 0);
        frame.close();
        document.body.dataset.frame = String(++frames);
      } else if (r.status !== 204) await sleep(500);
    } catch (e) { show('disconnected: retrying'); await sleep(1000); }
  }
}
function at(e) {
  const r = canvas.getBoundingClientRect();
  const x = (e.clientX - r.left) * canvas.width / r.width, y = (e.clientY - r.top) * canvas.height / r.height;
  return {x: Math.min(Math.max(x, 0), canvas.width), y: Math.min(Math.max(y, 0), canvas.height)};
}
function queue(ev) {
  if (!token || !canvas.width) return;
  const last = pending[pending.length - 1];
  if (ev.type === 'mousemove' && last && last.type === 'mousemove') pending[pending.length - 1] = ev;
  else pending.push(ev);
}
canvas.addEventListener('mousemove', e => queue(Object.assign({type: 'mousemove'}, at(e))));
canvas.addEventListener('mousedown', e => { canvas.focus(); queue(Object.assign({type: 'mousedown', button: e.button}, at(e))); e.preventDefault(); });
window.addEventListener('mouseup', e => { if (canvas.width) queue(Object.assign({type: 'mouseup', button: e.button}, at(e))); });
canvas.addEventListener('wheel', e => { queue(Object.assign({type: 'wheel', delta: e.deltaY < 0 ? 1 : -1}, at(e))); e.preventDefault(); }, {passive: false});
canvas.addEventListener('contextmenu', e => e.preventDefault());
const keys = new Set(['Tab','ArrowLeft','ArrowRight','ArrowUp','ArrowDown','PageUp','PageDown','Home','End','Insert',
  'Delete','Backspace',' ','Enter','Escape','a','c','v','x','y','z','Control','Shift','Alt']);
canvas.addEventListener('keydown', e => {
  if (keys.has(e.key)) queue({type: 'keydown', key: e.key});
  if (e.key.length === 1 && !e.ctrlKey && !e.altKey) queue({type: 'char', char: e.key});
  e.preventDefault();
});
canvas.addEventListener('keyup', e => { if (keys.has(e.key)) queue({type: 'keyup', key: e.key}); e.preventDefault(); });
async function send() {
  for (;;) {
    await sleep(30);
    if (!pending.length || !token) continue;
    const events = pending.splice(0, 100);
    try {
      const r = await fetch('/input', {method: 'POST', headers: {'Content-Type': 'application/json'},
                                        body: JSON.stringify({token, events})});
      if (r.status === 403) await control();
    } catch (e) {}
  }
}
control().then(() => { poll(); send(); });
</script></body></html>
)HTML";

std::string errorJson(const std::string& what) { return Json{{"error", what}}.dump(); }

}  // namespace

struct Server::Impl {
    FrontEndOptions options;
    ServeOptions serve;
    std::unique_ptr<SimulationThread> sim;
    httplib::Server http;
    std::thread httpThread, renderThread;
    int port = 0;

    std::mutex mutex;
    std::condition_variable frameReady, doneCv;
    std::shared_ptr<const std::string> jpeg;
    uint64_t sequence = 0;
    // Input messages accepted by POST /input, and how many of them the latest frame was drawn
    // after: a client times input-to-frame latency by waiting for X-Input to reach its message.
    uint64_t inputAccepted = 0, inputShown = 0, inputDrained = 0;
    std::string status = "{}";
    std::deque<render::InputEvent> input;
    std::string controller;                                 // the controlling client's token ("" = none)
    double controllerSeen = 0;                              // wall seconds of its last request
    double bucket = kMaxMessagesPerSecond, bucketTime = 0;  // the input rate limit (token bucket)
    bool stop = false, done = false;
    int exitCode = 0;
    std::string gl;

    static double now() { return wallSeconds(); }

    bool isController(const std::string& token) {  // with mutex held
        if (controller.empty() || token != controller) return false;
        controllerSeen = now();
        return true;
    }

    void renderLoop() {
        try {
            render::EglContext context;
            gl = context.description();
            InteractiveFrontEnd view(*sim, options.session, options.width, options.height);
            const double period = 1.0 / serve.fps;
            double last = now(), lastFrame = 0;
            uint64_t shownSim = 0;
            for (long frame = 0;;) {
                bool gotInput = false;
                {
                    std::lock_guard<std::mutex> lock(mutex);
                    if (stop) break;
                    gotInput = !input.empty();
                    for (const render::InputEvent& e : input) view.input(e);
                    input.clear();
                    inputDrained = inputAccepted;
                }
                const double t = now();
                // A frame when there is something new to show; one every half second regardless
                // (the panel's own state: a message, a text cursor).
                const bool due =
                    gotInput || view.inputPending() || sim->published() != shownSim || t - lastFrame > 0.5;
                if (!due || t - lastFrame < period) {
                    std::this_thread::sleep_for(std::chrono::milliseconds(3));
                    continue;
                }
                shownSim = sim->published();
                view.frame(t - last);
                last = t;
                lastFrame = t;
                auto encoded = std::make_shared<std::string>();
                const std::vector<unsigned char> bytes =
                    render::encodeJpeg(view.renderer().readColor(), serve.quality);
                encoded->assign(bytes.begin(), bytes.end());
                const std::string report = sessionReport(view, *sim, gl).dump();
                {
                    std::lock_guard<std::mutex> lock(mutex);
                    jpeg = encoded;
                    inputShown = inputDrained;
                    ++sequence;
                    status = report;
                }
                frameReady.notify_all();
                if (options.frames > 0 && ++frame >= options.frames) {
                    if (!options.report.empty())
                        writeFileAtomic(options.report, sessionReport(view, *sim, gl).dump(2) + "\n");
                    break;
                }
            }
        } catch (const std::exception& e) {
            std::fprintf(stderr, "orilla serve: %s\n", e.what());
            std::lock_guard<std::mutex> lock(mutex);
            exitCode = 1;
        }
        {
            std::lock_guard<std::mutex> lock(mutex);
            done = true;
        }
        doneCv.notify_all();
        frameReady.notify_all();
    }

    void routes() {
        http.set_payload_max_length(4 * kMaxInputBytes);  // httplib answers 413 beyond this
        http.set_read_timeout(5, 0);
        http.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr) {
            res.status = 500;
            res.set_content(errorJson("internal error"), "application/json");
        });
        http.Get("/", [](const httplib::Request&, httplib::Response& res) {
            res.set_header("Cache-Control", "no-store");
            res.set_content(kPage, "text/html; charset=utf-8");
        });
        // The latest frame newer than ?after=N, waiting for it up to 2 s (204 when none came).
        http.Get("/frame.jpg", [this](const httplib::Request& req, httplib::Response& res) {
            uint64_t after = 0;
            if (req.has_param("after")) {
                const std::string a = req.get_param_value("after");
                if (a.empty() || a.size() > 19 || a.find_first_not_of("0123456789") != std::string::npos) {
                    res.status = 400;
                    res.set_content(errorJson("after: expected a frame number"), "application/json");
                    return;
                }
                after = std::stoull(a);
            }
            std::unique_lock<std::mutex> lock(mutex);
            if (req.has_param("token")) isController(req.get_param_value("token"));
            frameReady.wait_for(lock, std::chrono::seconds(2),
                                [&] { return (jpeg && sequence > after) || done; });
            if (!jpeg || sequence <= after) {
                res.status = 204;
                return;
            }
            const std::shared_ptr<const std::string> frame = jpeg;
            res.set_header("X-Frame", std::to_string(sequence));
            res.set_header("X-Input", std::to_string(inputShown));
            res.set_header("Cache-Control", "no-store");
            lock.unlock();
            res.set_content(*frame, "image/jpeg");
        });
        http.Get("/status", [this](const httplib::Request& req, httplib::Response& res) {
            std::lock_guard<std::mutex> lock(mutex);
            Json j = Json::parse(status);
            j["frame"] = sequence;
            j["controlled"] = !controller.empty() && now() - controllerSeen < kControlTimeout;
            j["you_control"] =
                req.has_param("token") && !controller.empty() && req.get_param_value("token") == controller;
            res.set_header("Cache-Control", "no-store");
            res.set_content(j.dump(), "application/json");
        });
        // Control: free when nobody holds it or its holder has gone quiet.
        http.Post("/control", [this](const httplib::Request& req, httplib::Response& res) {
            std::lock_guard<std::mutex> lock(mutex);
            const bool mine = req.has_param("token") && isController(req.get_param_value("token"));
            if (!mine && !controller.empty() && now() - controllerSeen < kControlTimeout) {
                res.status = 409;
                res.set_content(errorJson("another client controls the session: watching"),
                                "application/json");
                return;
            }
            if (!mine) {
                std::random_device rd;
                char buf[33];
                std::snprintf(buf, sizeof(buf), "%08x%08x%08x%08x", rd(), rd(), rd(), rd());
                controller = buf;
                controllerSeen = now();
                bucket = kMaxMessagesPerSecond;
            }
            res.set_content(Json{{"token", controller}}.dump(), "application/json");
        });
        http.Post("/input", [this](const httplib::Request& req, httplib::Response& res) {
            const auto reject = [&](int code, const std::string& what) {
                res.status = code;
                res.set_content(errorJson(what), "application/json");
            };
            if (req.body.size() > kMaxInputBytes)
                return reject(413, "input message over " + std::to_string(kMaxInputBytes) + " bytes");
            Json j;
            try {
                j = Json::parse(req.body);
            } catch (const std::exception&) {
                return reject(400, "input: malformed JSON");
            }
            if (!j.is_object() || !j.contains("token") || !j["token"].is_string() || !j.contains("events") ||
                !j["events"].is_array())
                return reject(400, "input: expected {\"token\": string, \"events\": [...]}");
            if (j["events"].size() > kMaxEventsPerMessage)
                return reject(413, "input: more than " + std::to_string(kMaxEventsPerMessage) + " events");
            std::vector<render::InputEvent> events;
            try {
                for (size_t i = 0; i < j["events"].size(); ++i)
                    events.push_back(parseInputEvent(j["events"][i], options.width, options.height,
                                                     "input: /events/" + std::to_string(i)));
            } catch (const Error& e) {
                return reject(400, e.what());
            }
            std::lock_guard<std::mutex> lock(mutex);
            if (!isController(j["token"].get<std::string>()))
                return reject(403, "input: this client does not control the session (POST /control)");
            const double t = now();
            bucket =
                std::min<double>(kMaxMessagesPerSecond, bucket + (t - bucketTime) * kMaxMessagesPerSecond);
            bucketTime = t;
            if (bucket < 1)
                return reject(429, "input: more than " + std::to_string(kMaxMessagesPerSecond) +
                                       " messages per second");
            if (input.size() + events.size() > 8 * kMaxEventsPerMessage)
                return reject(429, "input: the panel is behind; message dropped");
            bucket -= 1;
            input.insert(input.end(), events.begin(), events.end());
            ++inputAccepted;
            res.set_content(Json{{"accepted", events.size()}, {"input", inputAccepted}}.dump(),
                            "application/json");
        });
    }
};

Server::Server(const FrontEndOptions& options, const ServeOptions& serve) : m(std::make_unique<Impl>()) {
    m->options = options;
    m->serve = serve;
    m->bucketTime = Impl::now();
    m->sim = std::make_unique<SimulationThread>(options.session, !options.paused);
    m->routes();
    if (serve.port == 0) {
        m->port = m->http.bind_to_any_port(serve.bind);
        if (m->port < 0) throw Error("--bind " + serve.bind + ": cannot listen there");
    } else {
        if (!m->http.bind_to_port(serve.bind, serve.port))
            throw Error("--bind " + serve.bind + " --port " + std::to_string(serve.port) +
                        ": cannot listen there (in use, or not an address of this machine)");
        m->port = serve.port;
    }
    m->renderThread = std::thread([this] { m->renderLoop(); });
    m->httpThread = std::thread([this] { m->http.listen_after_bind(); });
}

Server::~Server() {
    {
        std::lock_guard<std::mutex> lock(m->mutex);
        m->stop = true;
    }
    m->http.stop();
    m->frameReady.notify_all();
    if (m->httpThread.joinable()) m->httpThread.join();
    if (m->renderThread.joinable()) m->renderThread.join();
}

int Server::port() const { return m->port; }

bool Server::waitUntilDone(double seconds) {
    std::unique_lock<std::mutex> lock(m->mutex);
    return m->doneCv.wait_for(lock, std::chrono::duration<double>(seconds), [&] { return m->done; });
}

int Server::exitCode() const {
    std::lock_guard<std::mutex> lock(m->mutex);
    return m->exitCode;
}

bool serveAvailable() { return true; }

int serveCommand(int argc, char** argv) {
    FrontEndOptions o;
    ServeOptions s;
    parseFrontEndArgs(argc, argv, o, [&](const std::string& a, Args& args) {
        if (a == "--port")
            s.port = int(args.integer(a, 0));
        else if (a == "--bind")
            s.bind = args.value(a);
        else if (a == "--fps")
            s.fps = int(args.integer(a, 1));
        else if (a == "--quality")
            s.quality = int(args.integer(a, 1));
        else
            return false;
        if (s.port > 65535) throw UsageError("--port: at most 65535");
        if (s.quality > 100) throw UsageError("--quality: at most 100");
        return true;
    });
    if (!o.script.empty()) throw UsageError("--script: `orilla view` only (the page is the input here)");
    Server server(o, s);
    std::fprintf(stderr, "orilla serve: http://%s:%d/  (Ctrl-C stops)\n", s.bind.c_str(), server.port());
    if (s.bind == "127.0.0.1" || s.bind == "localhost")
        std::fprintf(
            stderr,
            "  from another machine: ssh -N -L %d:localhost:%d THIS_HOST, then open http://localhost:%d/\n",
            server.port(), server.port(), server.port());
    else
        std::fprintf(
            stderr,
            "  note: listening on %s: whoever reaches it can watch, and take control when it is free\n",
            s.bind.c_str());
    while (!server.waitUntilDone(0.2))
        if (interrupted()) return kInterruptedExit;
    return server.exitCode();
}

#else

bool serveAvailable() { return false; }
struct Server::Impl {};
Server::Server(const FrontEndOptions&, const ServeOptions&) {
    throw Error("this orilla was built without cpp-httplib (libcpp-httplib-dev): no `orilla serve`");
}
Server::~Server() = default;
int Server::port() const { return 0; }
bool Server::waitUntilDone(double) { return true; }
int Server::exitCode() const { return 1; }
int serveCommand(int argc, char** argv) {
    FrontEndOptions o;
    parseFrontEndArgs(argc, argv, o, [](const std::string&, Args&) { return false; });
    Server server(o, ServeOptions{});
    return 1;
}

#endif

}  // namespace orilla::app
