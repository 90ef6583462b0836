// Bindings of core/synth: a Synthesizer holding a loaded model and body (imos.synthesize keeps
// one per (model, body) pair). Motions cross as dicts of numpy arrays; bindings/imos/synth.py
// wraps them into imos.Motion. Bad requests raise ValueError, bad files imos.IoError.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.h"

#include "synth/synthesize.h"

namespace py = pybind11;

namespace imos::py_bindings {

namespace {

py::dict motion_dict(const Motion& m) {
  const py::ssize_t F = m.num_frames();
  py::dict d;
  d["poses"] = py::array_t<float>({F, py::ssize_t(kNumJoints), py::ssize_t(3)}, m.poses.data());
  d["transl"] = py::array_t<float>({F, py::ssize_t(3)}, m.transl.data());
  d["betas"] = py::array_t<float>({py::ssize_t(m.betas.size())}, m.betas.data());
  d["fps"] = m.fps;
  d["intent"] = m.intent;
  d["object_name"] = m.object_name;
  d["object_rotation"] = py::array_t<float>({F, py::ssize_t(3), py::ssize_t(3)}, m.object_rotation.data());
  d["object_translation"] = py::array_t<float>({F, py::ssize_t(3)}, m.object_translation.data());
  d["contact"] = py::array_t<uint8_t>({F, py::ssize_t(2)}, m.contact.data());
  d["seed"] = m.seed;
  return d;
}

}  // namespace

void bind_synth(py::module_& m) {
  m.def("default_model_path", &synth::default_model_path);
  py::class_<synth::Synthesizer>(m, "Synthesizer", "A loaded IMoS model and body (see imos.synthesize)")
      .def(py::init([](const std::string& model, const std::string& body) {
             py::gil_scoped_release release;  // loading the checkpoint takes a while
             return std::make_unique<synth::Synthesizer>(model, body);
           }),
           py::arg("model") = "", py::arg("body") = "")
      .def_property_readonly("intents", &synth::Synthesizer::intents)
      .def_property_readonly("objects", &synth::Synthesizer::objects)
      .def_property_readonly("model_path", &synth::Synthesizer::model_path)
      .def_property_readonly("body_path", &synth::Synthesizer::body_path)
      .def(
          "run",
          [](const synth::Synthesizer& s, const std::string& intent, const std::string& object, int64_t seed,
             int samples, double fps, double seconds, std::optional<Eigen::VectorXf> betas) {
            synth::SynthRequest rq;
            rq.intent = intent;
            rq.object = object;
            rq.seed = seed;
            rq.samples = samples;
            rq.fps = fps;
            rq.seconds = seconds;
            if (betas) rq.betas = *betas;
            std::vector<Motion> out;
            {
              py::gil_scoped_release release;
              out = s.run(rq);
            }
            py::list motions;
            for (const Motion& mo : out) motions.append(motion_dict(mo));
            return motions;
          },
          py::arg("intent"), py::arg("object"), py::arg("seed") = 0, py::arg("samples") = 1, py::arg("fps") = 30.0,
          py::arg("seconds") = 0.0, py::arg("betas") = py::none(),
          "`samples` motions as dicts of arrays (imos.synthesize wraps them).");
}

}  // namespace imos::py_bindings
