#include "sim/core/file_io.h"

#include <filesystem>
#include <fstream>

#include "sim/core/error.h"

namespace orilla {

void writeFileAtomic(const std::string& path, const std::function<void(std::ostream&)>& write) {
    const std::string tmp = path + ".tmp";
    {
        std::ofstream o(tmp, std::ios::binary | std::ios::trunc);
        if (!o) throw Error(path + ": cannot write");
        write(o);
        if (!o.flush()) throw Error(path + ": write failed");
    }
    std::filesystem::rename(tmp, path);
}

void writeFileAtomic(const std::string& path, const std::string& text) {
    writeFileAtomic(path, [&](std::ostream& o) { o << text; });
}

}  // namespace orilla
