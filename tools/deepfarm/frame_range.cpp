#include "frame_range.h"

#include <deep/error.h>

#include <cctype>
#include <cstdio>

namespace deepfarm {

std::vector<int> parseFrameRange(const std::string& s) {
    int a = -1, b = -1;
    char dash = 0, extra = 0;
    const int n = std::sscanf(s.c_str(), "%d%c%d%c", &a, &dash, &b, &extra);
    if (n == 1 && s.find_first_not_of("0123456789") == std::string::npos)
        b = a;
    else if (n != 3 || dash != '-' || s.find_first_not_of("0123456789-") != std::string::npos)
        throw deep::Error("--frames: expected FIRST-LAST or FRAME, got \"" + s + "\"");
    if (a < 0 || b < a || b - a >= 100000)
        throw deep::Error("--frames: " + s + " is not a range of frame numbers");
    std::vector<int> out;
    for (int f = a; f <= b; ++f) out.push_back(f);
    return out;
}

bool isPattern(const std::string& s) {
    for (std::size_t i = 0; i < s.size(); ++i)
        if (s[i] == '%') {
            if (i + 1 < s.size() && s[i + 1] == '%')
                ++i;
            else
                return true;
        }
    return false;
}

std::string expandPattern(const std::string& pattern, int frame) {
    std::string out;
    bool used = false;
    for (std::size_t i = 0; i < pattern.size(); ++i) {
        if (pattern[i] != '%') {
            out += pattern[i];
            continue;
        }
        if (i + 1 < pattern.size() && pattern[i + 1] == '%') {
            out += '%';
            ++i;
            continue;
        }
        std::size_t j = i + 1;
        const bool zero = j < pattern.size() && pattern[j] == '0';
        if (zero) ++j;
        int width = 0;
        while (j < pattern.size() && std::isdigit((unsigned char)pattern[j]) && width < 100)
            width = width * 10 + (pattern[j++] - '0');
        if (used || j >= pattern.size() || pattern[j] != 'd')
            throw deep::Error(pattern +
                              ": a scene pattern takes one %d, %4d or %04d (the frame number)");
        std::string number = std::to_string(frame);
        if (int(number.size()) < width)
            number.insert(0, std::size_t(width) - number.size(), zero ? '0' : ' ');
        out += number;
        used = true;
        i = j;
    }
    return out;
}

} // namespace deepfarm
