// Binding a C++ stats struct as a read-only Python class whose attributes are the struct's
// fields in snake_case, with to_dict(), == and a repr listing every field.
#pragma once

#include "bindings.h"

#include <pybind11/stl.h>

#include <memory>
#include <string>
#include <vector>

namespace pydeep {

template <class T>
class StatsClass {
public:
    StatsClass(py::module_& m, const char* name, const char* doc)
        : cls_(m, name, doc), names_(std::make_shared<std::vector<std::string>>()) {
        cls_.def(py::init<>());
    }

    template <class M>
    StatsClass& field(const char* name, M T::*member, const char* doc = "") {
        cls_.def_readonly(name, member, doc);
        names_->push_back(name);
        return *this;
    }

    /// A value computed from the struct (an enum as its name, a C++ method).
    template <class F>
    StatsClass& computed(const char* name, F&& get, const char* doc = "") {
        cls_.def_property_readonly(name, std::forward<F>(get), doc);
        names_->push_back(name);
        return *this;
    }

    py::class_<T>& finish() {
        auto names = names_;
        const std::string type = py::str(cls_.attr("__name__")).template cast<std::string>();
        cls_.def(
            "to_dict",
            [names](py::object self) {
                py::dict d;
                for (const std::string& n : *names) {
                    py::object v = self.attr(n.c_str());
                    if (py::hasattr(v, "to_dict")) v = v.attr("to_dict")();
                    d[n.c_str()] = v;
                }
                return d;
            },
            "The fields as a dict (nested stats as dicts).");
        cls_.def("__eq__", [](py::object self, py::object other) {
            return py::type::of(self).is(py::type::of(other)) &&
                   self.attr("to_dict")().equal(other.attr("to_dict")());
        });
        cls_.def("__repr__", [names, type](py::object self) {
            std::string s = type + "(";
            for (std::size_t i = 0; i < names->size(); ++i) {
                py::object v = self.attr((*names)[i].c_str());
                s += (i ? ", " : "") + (*names)[i] + "=" + py::repr(v).cast<std::string>();
            }
            return s + ")";
        });
        return cls_;
    }

private:
    py::class_<T> cls_;
    std::shared_ptr<std::vector<std::string>> names_;
};

} // namespace pydeep
