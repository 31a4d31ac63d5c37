// DeepImage.from_arrays: a deep image built from numpy arrays (per-pixel counts plus one array a
// column), every shape and dtype checked first: a wrong one is a ValueError naming the argument.
#include "bindings.h"

#include <deep/channel.h>
#include <deep/mask.h>

#include <Imath/half.h>
#include <pybind11/stl.h>

#include <cstdint>
#include <cstring>
#include <limits>

namespace pydeep {

namespace {

using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;

std::string shapeText(const py::array& a) {
    std::string s = "(";
    for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
    return s + (a.ndim() == 1 ? ",)" : ")");
}

std::string dtypeText(const py::array& a) {
    return py::str(a.dtype()).cast<std::string>();
}

py::array asArray(py::handle value, const std::string& arg) {
    py::array a = py::array::ensure(value);
    if (!a)
        argError(arg.c_str(), "expected a numpy array, got " + py::repr(value).cast<std::string>());
    return a;
}

/// A 1-D array of `n` values; ValueError naming `arg` otherwise.
py::array column(py::handle value, const std::string& arg, std::size_t n) {
    py::array a = asArray(value, arg);
    if (a.ndim() != 1 || std::size_t(a.shape(0)) != n)
        argError(arg.c_str(), "expected shape (" + std::to_string(n) +
                                  ",) (one value a sample, sum of counts), got " + shapeText(a));
    return a;
}

/// A float column (float16, float32 or float64) as float32 values.
FloatArray floatColumn(py::handle value, const std::string& arg, std::size_t n) {
    py::array a = column(value, arg, n);
    if (a.dtype().kind() != 'f')
        argError(arg.c_str(),
                 "expected a float dtype (float16, float32 or float64), got " + dtypeText(a));
    return FloatArray(a);
}

/// An integer column whose values must fit `T` (unsigned), as T.
template <class T>
py::array_t<T, py::array::c_style | py::array::forcecast>
uintColumn(py::handle value, const std::string& arg, std::size_t n) {
    py::array a = column(value, arg, n);
    const char kind = a.dtype().kind();
    if (kind != 'u' && kind != 'i')
        argError(arg.c_str(), "expected an unsigned integer dtype, got " + dtypeText(a));
    if (kind == 'i' || a.dtype().itemsize() > int(sizeof(T))) {
        const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast> v(a);
        for (py::ssize_t i = 0; i < v.size(); ++i)
            if (v.data()[i] < 0 || std::uint64_t(v.data()[i]) > std::numeric_limits<T>::max())
                argError(arg.c_str(), "value " + std::to_string(v.data()[i]) + " at index " +
                                          std::to_string(i) + " is out of range for uint" +
                                          std::to_string(8 * sizeof(T)));
    }
    return py::array_t<T, py::array::c_style | py::array::forcecast>(a);
}

bool reservedName(const std::string& n) {
    for (const char* r : {"Z", "ZBack", "deepabuf.sp1", "deepabuf.sp2", "deepmeta.flags",
                          "spmask.1", "spmask.2", "spmask.3", "spmask.flags"})
        if (n == r) return true;
    return false;
}

struct ChannelInput {
    deep::Channel channel;
    py::array values;
};

deep::ChannelType parseType(const std::string& t, const std::string& arg) {
    if (t == "half") return deep::ChannelType::Half;
    if (t == "float") return deep::ChannelType::Float;
    if (t == "uint") return deep::ChannelType::Uint;
    argError(arg.c_str(), "channel type must be 'half', 'float' or 'uint', got '" + t + "'");
}

/// name -> array (type from the dtype: float16 half, float32/float64 float, uint32 uint) or
/// name -> (array, type).
std::vector<ChannelInput> channelInputs(py::handle channels, std::size_t n) {
    std::vector<ChannelInput> out;
    if (channels.is_none()) return out;
    if (!py::isinstance<py::dict>(channels))
        argError("channels", "expected a dict of channel name -> array");
    for (auto item : py::reinterpret_borrow<py::dict>(channels)) {
        if (!py::isinstance<py::str>(item.first)) argError("channels", "names must be strings");
        const std::string name = item.first.cast<std::string>();
        const std::string arg = "channels['" + name + "']";
        if (name.empty() || reservedName(name))
            argError(arg.c_str(), "'" + name +
                                      "' is not a channel name here (depth, masks and flags "
                                      "are the z, zback, masks and flags arguments)");
        py::handle values = item.second;
        std::string type;
        if (py::isinstance<py::tuple>(values)) {
            const py::tuple t = py::reinterpret_borrow<py::tuple>(values);
            if (t.size() != 2 || !py::isinstance<py::str>(t[1]))
                argError(arg.c_str(), "expected an array or (array, 'half'|'float'|'uint')");
            values = t[0];
            type = t[1].cast<std::string>();
        }
        py::array a = column(values, arg, n);
        const char kind = a.dtype().kind();
        deep::Channel ch;
        ch.name = name;
        if (!type.empty()) {
            ch.type = parseType(type, arg);
            if (ch.type == deep::ChannelType::Uint ? (kind != 'u' && kind != 'i') : kind != 'f')
                argError(arg.c_str(),
                         "a " + type + " channel needs " +
                             (ch.type == deep::ChannelType::Uint ? "integer" : "float") +
                             " values, got " + dtypeText(a));
        } else if (kind == 'f') {
            ch.type =
                a.dtype().itemsize() == 2 ? deep::ChannelType::Half : deep::ChannelType::Float;
        } else if (kind == 'u' && a.dtype().itemsize() == 4) {
            ch.type = deep::ChannelType::Uint;
        } else {
            argError(arg.c_str(), "expected float16 (half), float32/float64 (float) or uint32 "
                                  "(uint) values, got " +
                                      dtypeText(a));
        }
        out.push_back({ch, a});
    }
    return out;
}

ImagePtr fromArrays(py::object countsArg, py::object z, py::object zback, py::object channels,
                    py::object masks, py::object flags, py::object dataWindow,
                    py::object displayWindow, const std::string& state) {
    // Counts, and the window they cover.
    py::array counts = asArray(countsArg, "counts");
    if (counts.ndim() != 2)
        argError("counts", "expected a 2-D array (height, width), got shape " + shapeText(counts));
    if (counts.dtype().kind() != 'u' && counts.dtype().kind() != 'i')
        argError("counts", "expected an integer dtype, got " + dtypeText(counts));
    const py::ssize_t h = counts.shape(0), w = counts.shape(1);
    deep::Box2i dw(Imath::V2i(0, 0), Imath::V2i(int(w) - 1, int(h) - 1));
    if (!dataWindow.is_none()) {
        dw = toBox(dataWindow, "data_window");
        const py::ssize_t dww = dw.isEmpty() ? 0 : py::ssize_t(dw.max.x) - dw.min.x + 1;
        const py::ssize_t dwh = dw.isEmpty() ? 0 : py::ssize_t(dw.max.y) - dw.min.y + 1;
        if (dww != w || dwh != h)
            argError("counts", "shape " + shapeText(counts) +
                                   " does not match the data window's (height, width) (" +
                                   std::to_string(dwh) + ", " + std::to_string(dww) + ")");
    }
    const deep::Box2i disp = displayWindow.is_none() ? dw : toBox(displayWindow, "display_window");
    std::vector<std::uint32_t> countValues(std::size_t(h * w));
    std::uint64_t total = 0;
    {
        const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast> c(counts);
        if (counts.dtype().kind() == 'u' && counts.dtype().itemsize() == 8) {
            const py::array_t<std::uint64_t, py::array::c_style | py::array::forcecast> u(counts);
            for (py::ssize_t i = 0; i < u.size(); ++i)
                if (u.data()[i] > std::numeric_limits<std::uint32_t>::max())
                    argError("counts", "count " + std::to_string(u.data()[i]) +
                                           " is out of range for uint32");
        }
        for (py::ssize_t i = 0; i < c.size(); ++i) {
            const std::int64_t v = c.data()[i];
            if (v < 0 || v > std::int64_t(std::numeric_limits<std::uint32_t>::max()))
                argError("counts", "count " + std::to_string(v) + " at pixel index " +
                                       std::to_string(i) + " is out of range (0 .. 2^32-1)");
            countValues[std::size_t(i)] = std::uint32_t(v);
            total += std::uint64_t(v);
        }
    }
    const std::size_t n = std::size_t(total);

    // Every column checked before anything is allocated.
    const bool anySample = n > 0;
    if (z.is_none() && anySample && !zback.is_none()) argError("zback", "given without z");
    FloatArray zv, zbv;
    if (!z.is_none()) zv = floatColumn(z, "z", n);
    if (!zback.is_none()) zbv = floatColumn(zback, "zback", n);
    py::array_t<std::uint64_t, py::array::c_style | py::array::forcecast> mv;
    if (!masks.is_none()) {
        py::array a = column(masks, "masks", n);
        if (a.dtype().kind() != 'u' || a.dtype().itemsize() != 8)
            argError("masks", "expected uint64 (mask bits), got " + dtypeText(a) +
                                  " (an int64 array of bits: pass a.view(numpy.uint64))");
        mv = decltype(mv)(a);
    }
    py::array_t<std::uint32_t, py::array::c_style | py::array::forcecast> fv;
    if (!flags.is_none()) fv = uintColumn<std::uint32_t>(flags, "flags", n);
    std::vector<ChannelInput> inputs = channelInputs(channels, n);
    std::vector<py::array> converted;
    for (ChannelInput& in : inputs) {
        if (in.channel.type == deep::ChannelType::Uint)
            converted.push_back(
                uintColumn<std::uint32_t>(in.values, "channels['" + in.channel.name + "']", n));
        else
            converted.push_back(FloatArray(in.values));
    }
    deep::DeepState st = deep::DeepState::Messy;
    {
        bool known = false;
        for (deep::DeepState s : {deep::DeepState::Messy, deep::DeepState::Sorted,
                                  deep::DeepState::NonOverlapping, deep::DeepState::Tidy})
            if (state == deep::toString(s)) st = s, known = true;
        if (!known)
            argError("state", "expected 'messy', 'sorted', 'non-overlapping' or 'tidy', got '" +
                                  state + "'");
    }

    std::vector<deep::Channel> chans;
    for (const ChannelInput& in : inputs) chans.push_back(in.channel);
    auto image = std::make_shared<deep::DeepImage>(dw, disp, chans);
    image->setSampleCounts(countValues);
    if (n) {
        // (A default-constructed array_t is an empty array, not a null one: test the arguments.)
        if (!z.is_none()) std::memcpy(image->zFront(), zv.data(), n * 4);
        if (!zback.is_none())
            std::memcpy(image->zBack(), zbv.data(), n * 4);
        else if (!z.is_none())
            std::memcpy(image->zBack(), zv.data(), n * 4);
        if (!masks.is_none()) std::memcpy(image->masks(), mv.data(), n * 8);
        if (!flags.is_none()) std::memcpy(image->flags(), fv.data(), n * 4);
        for (std::size_t c = 0; c < inputs.size(); ++c) {
            if (inputs[c].channel.type == deep::ChannelType::Uint) {
                std::memcpy(image->uintData(int(c)), converted[c].data(), n * 4);
                continue;
            }
            float* dst = image->channelData(int(c));
            std::memcpy(dst, converted[c].data(), n * 4);
            if (inputs[c].channel.type == deep::ChannelType::Half) // what the file will hold
                for (std::size_t i = 0; i < n; ++i) dst[i] = float(Imath::half(dst[i]));
        }
    }
    image->setHasZ(!z.is_none());
    image->setHasZBack(!zback.is_none());
    image->setHasMasks(!masks.is_none() || !flags.is_none());
    image->setState(st);
    return image;
}

} // namespace

void bindFromArrays(py::module_& m) {
    auto cls = py::reinterpret_borrow<py::class_<deep::DeepImage, ImagePtr>>(m.attr("DeepImage"));
    cls.def_static(
        "from_arrays", &fromArrays, py::arg("counts"), py::kw_only(), py::arg("z") = py::none(),
        py::arg("zback") = py::none(), py::arg("channels") = py::none(),
        py::arg("masks") = py::none(), py::arg("flags") = py::none(),
        py::arg("data_window") = py::none(), py::arg("display_window") = py::none(),
        py::arg("state") = "messy",
        "A deep image from numpy arrays (copied into the image's own memory).\n\n"
        "counts: (height, width) integers, samples a pixel, row by row over the data window.\n"
        "z, zback: float arrays of sum(counts) values (zback defaults to z: point samples; "
        "without z the image has no Z channel and depths are 0).\n"
        "channels: {name: array}; the dtype gives the type (float16 'half', float32/float64 "
        "'float', uint32 'uint'), or {name: (array, 'half'|'float'|'uint')} (half values are "
        "rounded to half, as the file will hold them). Roles follow OpenEXR naming (A, AR..., "
        "layer.A are alpha; uint channels are ids).\n"
        "masks: uint64 subpixel bits; flags: unsigned integer flag bits (either one makes the "
        "image write mask and flag channels).\n"
        "data_window: a Box or (x_min, y_min, x_max, y_max), default (0, 0, width-1, "
        "height-1); display_window defaults to it. state: the deepImageState claim.\n"
        "A wrong shape, dtype or value is a ValueError naming the argument.");
}

} // namespace pydeep
