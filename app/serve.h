// `orilla serve SCENE [--port P] [--bind ADDR]`: the interactive session rendered headlessly (EGL)
// and served to a browser: the page polls the latest frame as JPEG and posts its mouse and
// keyboard input back to the same panel `orilla view` shows. One client controls at a time (a
// token from POST /control), the others watch. Input messages are checked (size, JSON, event
// fields, rate) and rejected with a 4xx status; the server stays up. HTTP: cpp-httplib.
#pragma once

#include <memory>
#include <string>

#include "app/interactive.h"

namespace orilla::app {

struct ServeOptions {
    std::string bind = "127.0.0.1";
    int port = 8080;   // 0: any free port
    int fps = 30;      // the most frames per second rendered and offered
    int quality = 80;  // JPEG quality
};

// Limits on input messages (POST /input).
constexpr size_t kMaxInputBytes = 16 * 1024;
constexpr size_t kMaxEventsPerMessage = 128;
constexpr int kMaxMessagesPerSecond = 60;
constexpr double kControlTimeout = 15;  // seconds without a sign of the controller: control is free

// The server and its render thread, running until destroyed (tests drive it in-process).
class Server {
public:
    Server(const FrontEndOptions& options, const ServeOptions& serve);  // binds, starts; throws Error
    ~Server();
    int port() const;
    bool waitUntilDone(double seconds);  // --frames reached (or stopped); false on timeout
    int exitCode() const;

private:
    struct Impl;
    std::unique_ptr<Impl> m;
};

bool serveAvailable();  // built with cpp-httplib
int serveCommand(int argc, char** argv);

}  // namespace orilla::app
