// Reads an MP4 back for the tests: FFmpeg's demuxer and decoder (what a player does), and the order
// of the file's top-level boxes (the index before the media: faststart).
#pragma once

#include <string>

namespace orilla::test {

struct VideoProbe {
    bool available = false;  // the tests were built with FFmpeg's libraries
    std::string error;       // empty when the file opened and decoded to its end
    long decodedFrames = 0;
    double seconds = 0;  // the video stream's duration (the sum of its frames' durations)
    int width = 0, height = 0;
    bool indexFirst = false;  // the moov box comes before the mdat box
};

VideoProbe probeVideo(const std::string& path);

}  // namespace orilla::test
