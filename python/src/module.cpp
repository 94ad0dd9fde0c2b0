// The `semfuse` Python module (pybind11): datasets from disk or NumPy arrays, per-sensor fusion,
// models, the simulator and the metrics, with every volume a NumPy array in the library's
// layout (docs/python.md). Long calls release the GIL; errors arrive as the CLI's messages.
#include "arrays.h"

#include "core/error.h"
#include "core/palette.h"
#include "fusion/dataset_fusion.h"
#include "io/dataset_reader.h"
#include "mesh/class_surfaces.h"
#include "nn/reconstruction_model.h"
#include "pipeline/evaluate_job.h"
#include "learned/reconstruct_job.h"
#include "pipeline/simulate_job.h"
#include "sim/simulated_dataset.h"

#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include <memory>
#include <mutex>

namespace py = pybind11;

namespace semfuse::python {

namespace {

// ---- progress ----------------------------------------------------------------------------

/// A Python progress callback called from C++ work running without the GIL: takes the GIL per
/// call; the first exception it raises is kept (later calls are skipped) and re-raised once
/// the work returns, so that no Python error crosses C++ code.
class Progress {
 public:
  explicit Progress(py::object callback) : callback_(std::move(callback)) {}
  ~Progress() {
    py::gil_scoped_acquire gil;
    callback_ = py::object();
  }

  void operator()(const std::string& stage, size_t done, size_t total) {
    if (callback_.is_none()) return;
    std::lock_guard<std::mutex> lock(mutex_);
    if (failed_) return;
    py::gil_scoped_acquire gil;
    try {
      callback_(stage, done, total);
    } catch (py::error_already_set& e) {
      failed_ = true;
      error_ = std::make_unique<py::error_already_set>(std::move(e));
    }
  }
  fusion::ProgressFn fn() {
    return [this](const std::string& stage, size_t done, size_t total) { (*this)(stage, done, total); };
  }
  /// Call with the GIL held, after the work.
  void rethrow() {
    if (error_) {
      py::error_already_set e = std::move(*error_);
      error_.reset();
      throw e;
    }
  }

 private:
  py::object callback_;
  std::mutex mutex_;
  bool failed_ = false;
  std::unique_ptr<py::error_already_set> error_;
};

/// Runs `work` without the GIL, reporting to `callback` (None: silent).
template <typename F>
auto withoutGil(const py::object& callback, F&& work) {
  Progress progress(callback);
  using R = decltype(work(progress));
  if constexpr (std::is_void_v<R>) {
    {
      py::gil_scoped_release release;
      work(progress);
    }
    progress.rethrow();
  } else {
    std::optional<R> result;
    {
      py::gil_scoped_release release;
      result.emplace(work(progress));
    }
    progress.rethrow();
    return std::move(*result);
  }
}

pipeline::JobProgress jobProgress(Progress& progress) {
  pipeline::JobProgress p;
  p.stage = progress.fn();
  return p;
}

// ---- datasets from arrays ----------------------------------------------------------------

/// Frames given as arrays, copied once into C++ images so that the loaders (called from
/// prefetch threads, without the GIL) never touch Python objects.
std::vector<core::Frame> framesFromArrays(const py::object& depth_like, const py::object& poses_like,
                                          const py::object& labels, const py::object& probabilities,
                                          const std::string& sensor) {
  const auto d = asArray<float>(py::array::ensure(depth_like), "depth", {-1, -1, -1});
  const auto P = asArray<double>(py::array::ensure(poses_like), "poses", {d.shape(0), 4, 4});
  const int n = int(d.shape(0)), h = int(d.shape(1)), w = int(d.shape(2));
  std::optional<py::array_t<uint16_t, py::array::c_style | py::array::forcecast>> l;
  std::optional<py::array_t<float, py::array::c_style | py::array::forcecast>> prob;
  if (!labels.is_none()) l = asArray<uint16_t>(py::array::ensure(labels), "labels", {n, h, w});
  if (!probabilities.is_none()) prob = asArray<float>(py::array::ensure(probabilities), "probabilities", {n, h, w, -1});
  std::vector<core::Frame> frames(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    core::Frame& f = frames[size_t(i)];
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) m(r, c) = P.at(i, r, c);
    f.T_world_camera = core::RigidTransform::fromMatrix(m, "sensor '" + sensor + "' pose " + std::to_string(i));
    f.depth_m = core::DepthImage(w, h, 1, 0.f);
    std::copy_n(d.data(i, 0, 0), size_t(w) * h, f.depth_m.data());
    if (l) {
      f.labels = core::LabelImage(w, h, 1, core::kNoLabel);
      std::copy_n(l->data(i, 0, 0), size_t(w) * h, f.labels.data());
    }
    if (prob) {
      const int k = int(prob->shape(3));
      f.label_probs = core::Image<float>(w, h, k, 0.f);
      std::copy_n(prob->data(i, 0, 0, 0), size_t(w) * h * k, f.label_probs.data());
    }
    core::validateFrame(f, w, h, "sensor '" + sensor + "' frame " + std::to_string(i));
  }
  return frames;
}

void addSensor(core::Dataset& ds, const std::string& name, const py::object& depth, const py::object& intrinsics,
               const py::object& poses, const py::object& labels, const py::object& probabilities,
               const std::string& model, double frame_rate_hz) {
  for (const auto& s : ds.sensors)
    if (s.info().name == name) throw std::invalid_argument("the dataset already has a sensor '" + name + "'");
  auto frames = std::make_shared<const std::vector<core::Frame>>(framesFromArrays(depth, poses, labels, probabilities, name));
  core::SensorInfo info;
  info.name = name;
  info.model = model;
  info.intrinsics = intrinsicsFrom(intrinsics, frames->empty() ? 0 : frames->front().depth_m.width(),
                                   frames->empty() ? 0 : frames->front().depth_m.height());
  info.intrinsics.validate("sensor '" + name + "'");
  info.frame_rate_hz = frame_rate_hz;
  std::vector<double> stamps;
  std::vector<core::RigidTransform> T;
  for (size_t i = 0; i < frames->size(); ++i) {
    stamps.push_back(double(i) / frame_rate_hz);
    T.push_back((*frames)[i].T_world_camera);
  }
  ds.sensors.emplace_back(info, stamps, T, [frames](size_t i) { return frames->at(i); });
}

// ---- results -----------------------------------------------------------------------------

/// `fuse`'s result: the per-sensor volumes and what `semfuse fuse` derives from them.
struct Fusion {
  core::LabelSet labels;
  std::unique_ptr<fusion::MultiSensorFuser> fuser;
  std::vector<float> data_term;  ///< uniform mean of the sensors' normalised data terms
  core::LabelVolume input_labels;
  core::TsdfVolume tsdf;
  std::vector<uint8_t> observed;
  std::string bounds_source;

  size_t sensorIndex(const std::string& name) const {
    for (size_t s = 0; s < fuser->numSensors(); ++s)
      if (fuser->sensorName(s) == name) return s;
    std::string names;
    for (size_t s = 0; s < fuser->numSensors(); ++s) names += (s ? ", " : "") + fuser->sensorName(s);
    throw std::invalid_argument("no sensor '" + name + "' in this fusion (sensors: " + names + ")");
  }
};

/// `Model.reconstruct`'s result.
struct Reconstruction {
  core::LabelSet labels;
  std::vector<std::string> sensors;
  pipeline::ReconstructedScene run;
};

py::dict meshDict(const std::vector<mesh::ClassSurface>& surfaces, const core::LabelSet& labels) {
  py::dict out;
  for (const mesh::ClassSurface& s : surfaces) out[py::str(labels.name(s.label))] = meshArrays(s.mesh);
  return out;
}

py::dict metricsDict(const pipeline::Evaluation& e) {
  return py::module_::import("json").attr("loads")(e.json.dump()).cast<py::dict>();
}

core::Dataset openDataset(const std::string& path, const std::string& format) {
  return io::openDataset(path, io::parseDatasetFormat(format));
}

}  // namespace

PYBIND11_MODULE(_semfuse, m) {
  m.doc() = "semfuse: learned semantic multi-sensor depth map fusion (C++ core).";
  static py::exception<core::IoError> io_error(m, "IoError", PyExc_OSError);
  static py::exception<core::ModelError> model_error(m, "ModelError", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const core::IoError& e) {
      PyErr_SetString(io_error.ptr(), e.what());
    } catch (const core::ModelError& e) {
      PyErr_SetString(model_error.ptr(), e.what());
    }
  });
  m.attr("__version__") = SEMFUSE_VERSION;

  py::class_<core::Grid>(m, "Grid", "An axis-aligned voxel grid: voxel (i, j, k) has its centre at origin + voxel_size·(i, j, k); arrays are [z, y, x].")
      .def_property_readonly("origin", [](const core::Grid& g) { return vectorArray(g.origin_m); },
                             "World position (metres) of voxel (0, 0, 0)'s centre.")
      .def_readonly("voxel_size", &core::Grid::voxel_size_m, "Voxel edge (metres).")
      .def_property_readonly("dims", [](const core::Grid& g) { return py::make_tuple(g.dims.x(), g.dims.y(), g.dims.z()); },
                             "(nx, ny, nz).")
      .def_property_readonly("shape", [](const core::Grid& g) { return py::make_tuple(g.dims.z(), g.dims.y(), g.dims.x()); },
                             "(nz, ny, nx): the shape of every volume array.")
      .def("voxel_centers", [](const core::Grid& g, const py::array& ijk) { return voxelCenters(g, ijk); }, py::arg("ijk"),
           "World centres (N, 3) of voxels given as (N, 3) integer (i, j, k) = (x, y, z) indices.")
      .def("__repr__", [](const core::Grid& g) { return "<semfuse.Grid " + g.describe() + ">"; });

  py::class_<core::LabelVolume>(m, "LabelVolume", "Labels on a grid: 0 … K−1 (free space K − 1), 255 unknown.")
      .def_readonly("grid", &core::LabelVolume::grid)
      .def_property_readonly("labels", [](py::object self) {
        auto& v = self.cast<core::LabelVolume&>();
        return volumeView(v.labels, v.grid, self);
      }, "uint8 array [z, y, x] (a view).");

  py::class_<core::Frame>(m, "Frame", "One observation: depth (metres, 0 invalid) and what else the sensor records.")
      .def_property_readonly("depth", [](py::object self) { return imageView(self.cast<core::Frame&>().depth_m, self); },
                             "float32 [h, w], metres, 0 where invalid.")
      .def_property_readonly("labels", [](py::object self) -> py::object {
        auto& f = self.cast<core::Frame&>();
        return f.labels.empty() ? py::none() : py::object(imageView(f.labels, self));
      }, "uint16 [h, w] class per pixel (65535 unknown), or None.")
      .def_property_readonly("intensity", [](py::object self) -> py::object {
        auto& f = self.cast<core::Frame&>();
        return f.intensity.empty() ? py::none() : py::object(imageView(f.intensity, self));
      }, "uint8 [h, w], or None.")
      .def_property_readonly("outlier_mask", [](py::object self) -> py::object {
        auto& f = self.cast<core::Frame&>();
        return f.outlier_mask.empty() ? py::none() : py::object(imageView(f.outlier_mask, self));
      }, "uint8 [h, w]: 1 where the simulator injected an outlier (noisy-kinect), or None.")
      .def_property_readonly("pose", [](const core::Frame& f) { return matrixArray(f.T_world_camera.matrix()); },
                             "4×4 camera-to-world (camera x right, y down, z forward).");

  py::class_<core::SensorStream>(m, "Sensor", "One sensor's stream of frames, loaded lazily.")
      .def_property_readonly("name", [](const core::SensorStream& s) { return s.info().name; })
      .def_property_readonly("model", [](const core::SensorStream& s) { return s.info().model; })
      .def_property_readonly("intrinsics", [](const core::SensorStream& s) { return intrinsicsDict(s.info().intrinsics); },
                             "{'fx', 'fy', 'cx', 'cy', 'width', 'height'}.")
      .def("__len__", &core::SensorStream::size)
      .def("frame", [](const core::SensorStream& s, size_t i) {
        if (i >= s.size()) throw py::index_error("frame " + std::to_string(i) + " of " + std::to_string(s.size()));
        py::gil_scoped_release release;
        return s.load(i);
      }, py::arg("index"), "Loads frame `index` (reads its files).")
      .def_property_readonly("poses", [](const core::SensorStream& s) {
        py::array_t<double> out({py::ssize_t(s.size()), py::ssize_t(4), py::ssize_t(4)});
        auto a = out.mutable_unchecked<3>();
        for (size_t i = 0; i < s.size(); ++i) {
          const Eigen::Matrix4d m = s.pose(i).matrix();
          for (int r = 0; r < 4; ++r)
            for (int c = 0; c < 4; ++c) a(py::ssize_t(i), r, c) = m(r, c);
        }
        return out;
      }, "(N, 4, 4) camera-to-world poses.");

  py::class_<core::Dataset>(m, "Dataset", "A scene observed by one or more sensors, with optional ground truth.")
      .def(py::init([](const std::string& name, const py::object& classes) {
             core::Dataset ds;
             ds.name = name;
             ds.root = "arrays:" + name;
             ds.labels.classes = classes.is_none() ? std::vector<std::string>{"occupied"}
                                                   : classes.cast<std::vector<std::string>>();
             if (ds.labels.classes.empty()) throw std::invalid_argument("classes: at least one class");
             return ds;
           }),
           py::arg("name") = "arrays", py::arg("classes") = py::none(),
           "An empty dataset to fill with add_sensor; `classes` (free space excluded) default ['occupied'].")
      .def("add_sensor", &addSensor, py::arg("name"), py::arg("depth"), py::arg("intrinsics"), py::arg("poses"),
           py::arg("labels") = py::none(), py::arg("probabilities") = py::none(), py::arg("model") = "real",
           py::arg("frame_rate_hz") = 30.0,
           "Adds a sensor from arrays (copied): depth (N, h, w) metres (0 invalid; NaN, inf or negative are errors), "
           "intrinsics (fx, fy, cx, cy) or a 3×3 K or a dict, poses (N, 4, 4) camera-to-world, optional labels "
           "(N, h, w) class indices (65535 unknown) or probabilities (N, h, w, K−1).")
      .def("set_ground_truth",
           [](core::Dataset& d, const py::object& labels, const py::object& origin, double voxel_size, const py::object& visible) {
             const auto l = asArray<uint8_t>(py::array::ensure(labels), "labels", {-1, -1, -1});
             const auto o = asArray<double>(py::array::ensure(origin), "origin", {3});
             core::Grid g;
             g.origin_m = Eigen::Vector3d(o.at(0), o.at(1), o.at(2));
             g.voxel_size_m = voxel_size;
             g.dims = Eigen::Vector3i(int(l.shape(2)), int(l.shape(1)), int(l.shape(0)));
             g.validate("ground truth");
             core::LabelVolume gt(g);
             std::copy_n(l.data(), gt.labels.size(), gt.labels.begin());
             const int K = d.labels.numLabels();
             for (uint8_t v : gt.labels)
               if (v >= K && v != core::kUnknownLabel)
                 throw std::invalid_argument("ground truth: label " + std::to_string(v) + " but the dataset has " +
                                             std::to_string(K) + " labels (255 = unknown)");
             std::vector<uint8_t> mask;
             if (!visible.is_none()) {
               const auto m = asArray<uint8_t>(py::array::ensure(visible), "visible", {l.shape(0), l.shape(1), l.shape(2)});
               mask.assign(m.data(), m.data() + gt.labels.size());
             }
             d.ground_truth = std::move(gt);
             d.ground_truth_visible = std::move(mask);
           },
           py::arg("labels"), py::arg("origin"), py::arg("voxel_size"), py::arg("visible") = py::none(),
           "Sets the ground truth: labels [z, y, x] uint8 (0 … K−1, free K − 1, 255 unknown) with voxel (0, 0, 0)'s "
           "centre at `origin`; `visible` (same shape) marks the voxels of the paper's visible ground truth.")
      .def_readonly("name", &core::Dataset::name)
      .def_readonly("root", &core::Dataset::root)
      .def_property_readonly("classes", [](const core::Dataset& d) { return d.labels.classes; }, "Class names, free space excluded.")
      .def_property_readonly("sensors", [](const core::Dataset& d) {
        std::vector<std::string> names;
        for (const auto& s : d.sensors) names.push_back(s.info().name);
        return names;
      })
      // A copy (poses and a loader sharing the frames), so that add_sensor cannot leave it dangling.
      .def("sensor", [](const core::Dataset& d, const std::string& name) { return core::SensorStream(d.sensor(name)); },
           py::arg("name"))
      .def_property_readonly("ground_truth", [](py::object self) -> py::object {
        auto& d = self.cast<core::Dataset&>();
        if (!d.ground_truth) return py::none();
        return py::cast(*d.ground_truth, py::return_value_policy::reference_internal, self);
      }, "The ground-truth LabelVolume, or None.")
      .def_property_readonly("visible", [](py::object self) -> py::object {
        auto& d = self.cast<core::Dataset&>();
        if (d.ground_truth_visible.empty()) return py::none();
        return volumeView(d.ground_truth_visible, d.ground_truth->grid, self);
      }, "uint8 [z, y, x]: 1 where a dense perfect trajectory sees the ground-truth voxel, or None.");

  m.def("open_dataset", &openDataset, py::arg("path"), py::arg("format") = "auto",
        "Opens a dataset directory (native, 7-Scenes, TUM, ScanNet export, NYU) or a ScanNet .sens file; "
        "format: auto, native, 7scenes, tum, scannet, nyu.");

  m.def("simulate_room",
        [](uint64_t seed, int index, std::vector<std::string> sensors, int frames, int width, int height,
           double voxel_size, bool visible, py::object progress) {
          sim::SimulationOptions o;
          o.scenes = index + 1;
          o.seed = seed;
          o.sensors = std::move(sensors);
          o.frames = frames;
          o.width = width;
          o.height = height;
          o.voxel_size_m = voxel_size;
          o.validate();
          return withoutGil(progress, [&](Progress& p) {
            p("simulate", 0, 1);
            sim::SimulatedScene s = sim::simulateScene(o, sim::sensorSpecs(o), index);
            if (visible) s.dataset.ground_truth_visible = pipeline::visibleVoxels(s, width, height);
            p("simulate", 1, 1);
            return std::move(s.dataset);
          });
        },
        py::arg("seed") = 0, py::arg("index") = 0, py::arg("sensors") = std::vector<std::string>{"perfect", "kinect"},
        py::arg("frames") = 100, py::arg("width") = 320, py::arg("height") = 240, py::arg("voxel_size") = 0.05,
        py::arg("visible") = true, py::arg("progress") = py::none(),
        "Room `index` of `semfuse simulate --seed SEED` (the same room, trajectory and frames), in memory; frames "
        "are simulated when loaded. With `visible`, the paper's visible ground truth is computed too.");

  py::class_<Fusion>(m, "Fusion", "Per-sensor semantic TSDF volumes on one grid and their uniform combination (what `semfuse fuse` writes).")
      .def_property_readonly("grid", [](const Fusion& f) { return f.fuser->grid(); })
      .def_property_readonly("classes", [](const Fusion& f) { return f.labels.classes; })
      .def_property_readonly("sensors", [](const Fusion& f) {
        std::vector<std::string> names;
        for (size_t s = 0; s < f.fuser->numSensors(); ++s) names.push_back(f.fuser->sensorName(s));
        return names;
      })
      .def_readonly("bounds_source", &Fusion::bounds_source)
      .def_property_readonly("tsdf", [](py::object self) { auto& f = self.cast<Fusion&>(); return volumeView(f.tsdf.tsdf, f.tsdf.grid, self); },
                             "float32 [z, y, x]: weight-averaged TSDF of all sensors (metres).")
      .def_property_readonly("weight", [](py::object self) { auto& f = self.cast<Fusion&>(); return volumeView(f.tsdf.weight, f.tsdf.grid, self); })
      .def_property_readonly("labels", [](py::object self) { auto& f = self.cast<Fusion&>(); return volumeView(f.input_labels.labels, f.input_labels.grid, self); },
                             "uint8 [z, y, x]: argmin of the data term, 255 where unobserved (the 'input' row).")
      .def_property_readonly("data_term", [](py::object self) {
        auto& f = self.cast<Fusion&>();
        return volumeView(f.data_term, f.fuser->grid(), self, f.fuser->numLabels());
      }, "float32 [z, y, x, K]: uniform mean of the sensors' normalised data terms.")
      .def_property_readonly("observed", [](py::object self) { auto& f = self.cast<Fusion&>(); return volumeView(f.observed, f.fuser->grid(), self); })
      .def("sensor_tsdf", [](py::object self, const std::string& name) {
        auto& f = self.cast<Fusion&>();
        return volumeView(f.fuser->tsdf(f.sensorIndex(name)).tsdf, f.fuser->grid(), self);
      }, py::arg("sensor"))
      .def("sensor_weight", [](py::object self, const std::string& name) {
        auto& f = self.cast<Fusion&>();
        return volumeView(f.fuser->tsdf(f.sensorIndex(name)).weight, f.fuser->grid(), self);
      }, py::arg("sensor"))
      .def("sensor_count", [](py::object self, const std::string& name) {
        auto& f = self.cast<Fusion&>();
        return volumeView(f.fuser->semantic(f.sensorIndex(name)).count, f.fuser->grid(), self);
      }, py::arg("sensor"), "uint32 [z, y, x]: frames that updated each voxel.")
      .def("sensor_data_term", [](const Fusion& f, const std::string& name) {
        const core::SemanticVolume& v = f.fuser->semantic(f.sensorIndex(name));
        return volumeCopy(v.normalisedDataTerm(), v.grid, v.num_labels);
      }, py::arg("sensor"), "float32 [z, y, x, K]: the sensor's mean data term (a new array).")
      .def("sensor_features", [](const Fusion& f, const std::string& name) {
        if (!f.fuser->featuresEnabled()) throw std::invalid_argument("no features: fuse with features=True");
        const core::FeatureVolume& v = f.fuser->features(f.sensorIndex(name));
        return volumeCopy(v.features(), v.grid, core::kNumFeatures);
      }, py::arg("sensor"),
           "float32 [z, y, x, 15]: the sensor's per-voxel confidence features (0–8 the 3×3 depth patch, 9–10 "
           "gradient mean and std, 11–12 stereo NCC mean and std, 13 fraction through isolated pixels, 14 measured "
           "depth; docs/model.md), 0 where unobserved.")
      .def("tsdf_mesh", [](const Fusion& f) {
        return meshArrays(mesh::classColouredTsdfSurface(f.tsdf, f.data_term, f.labels));
      }, "(vertices (N, 3) float32, faces (M, 3) int32, colours (N, 3) uint8) of the TSDF's zero level.")
      .def("class_meshes", [](const Fusion& f) { return meshDict(mesh::labelClassSurfaces(f.input_labels, f.labels), f.labels); },
           "{class: (vertices, faces, colours)}: one watertight mesh per class present.");

  m.def("fuse",
        [](const core::Dataset& ds, double voxel_size, py::object sensors, int frame_step, py::object bounds,
           double band, double max_depth, bool features, py::object progress) {
          fusion::DatasetFusionOptions o;
          o.voxel_size_m = voxel_size;
          if (!sensors.is_none()) o.sensors = sensors.cast<std::vector<std::string>>();
          if (frame_step < 1) throw std::invalid_argument("frame_step must be >= 1");
          o.frame_step = frame_step;
          if (!bounds.is_none()) o.bounds_m = boundsFrom(bounds);
          o.integrator.band_voxels = band;
          o.integrator.max_depth_m = max_depth;
          o.features = features;
          auto out = std::make_unique<Fusion>();
          out->labels = ds.labels;
          return withoutGil(progress, [&](Progress& p) {
            fusion::DatasetFusion run = fusion::fuseDataset(ds, o, p.fn());
            out->fuser = std::move(run.fuser);
            out->bounds_source = run.bounds_source;
            out->data_term = out->fuser->standardDataTerm();
            out->input_labels = out->fuser->inputLabels(out->data_term);
            out->tsdf = out->fuser->fusedTsdf();
            out->observed = out->fuser->observed();
            return std::move(out);
          });
        },
        py::arg("dataset"), py::arg("voxel_size") = 0.05, py::arg("sensors") = py::none(), py::arg("frame_step") = 1,
        py::arg("bounds") = py::none(), py::arg("band") = 2.0, py::arg("max_depth") = 0.0, py::arg("features") = false,
        py::arg("progress") = py::none(),
        "Fuses every sensor (or `sensors`) into its own semantic TSDF volume on one grid, as `semfuse fuse`: the "
        "grid from `bounds` ((xmin, ymin, zmin, xmax, ymax, zmax)), else the ground truth's, the dataset's, or "
        "the box of what the frames observe (sparse blocks: nothing cut off). progress(stage, done, total) is called "
        "as frames are integrated.");

  py::class_<nn::ReconstructionModel>(m, "Model", "A trained model: confidence networks and the unrolled primal-dual reconstruction network.")
      .def(py::init([](const std::string& path) {
             py::gil_scoped_release release;
             return nn::ReconstructionModel::load(path);
           }),
           py::arg("path"), "Loads a checkpoint (ModelError naming the file when it is not one).")
      .def_property_readonly("classes", [](const nn::ReconstructionModel& m) { return m.config().labels.classes; })
      .def_property_readonly("sensors", [](const nn::ReconstructionModel& m) { return m.config().sensors; })
      .def_property_readonly("fusion", [](const nn::ReconstructionModel& m) { return nn::toString(m.config().fusion); },
                             "'standard' (uniform mean) or 'learned' (per-sensor confidences).")
      .def_property_readonly("voxel_size", [](const nn::ReconstructionModel& m) { return m.config().voxel_size_m; })
      .def_property_readonly("num_parameters", &nn::ReconstructionModel::numParameters)
      .def("reconstruct",
           [](nn::ReconstructionModel& model, const core::Dataset& ds, py::object sensors, int frame_step,
              const std::string& weighting, double voxel_size, py::object bounds, int border, py::object progress) {
             pipeline::ReconstructRequest r;
             if (!sensors.is_none()) r.sensors = sensors.cast<std::vector<std::string>>();
             if (frame_step < 1) throw std::invalid_argument("frame_step must be >= 1");
             if (border < -1) throw std::invalid_argument("border must be >= 0 (or -1: automatic)");
             r.frame_step = frame_step;
             r.weighting = pipeline::parseFusionWeighting(weighting);
             r.voxel_size_m = voxel_size;
             if (!bounds.is_none()) r.bounds_m = boundsFrom(bounds);
             r.border_voxels = border;
             auto out = std::make_unique<Reconstruction>();
             out->labels = model.config().labels;
             return withoutGil(progress, [&](Progress& p) {
               out->run = pipeline::reconstructDataset(model, "model", ds, r, jobProgress(p));
               out->sensors = model.config().sensors;
               return std::move(out);
             });
           },
           py::arg("dataset"), py::arg("sensors") = py::none(), py::arg("frame_step") = 1, py::arg("weighting") = "model",
           py::arg("voxel_size") = 0.0, py::arg("bounds") = py::none(), py::arg("border") = -1,
           py::arg("progress") = py::none(),
           "Fuses the model's sensors of `dataset` and reconstructs the whole scene, as `semfuse reconstruct`. "
           "weighting: model, inverse-variance, inverse-depth (standard models). bounds: the scene box "
           "(xmin, ymin, zmin, xmax, ymax, zmax), as for fuse. border: unobserved voxels the network sees past the "
           "scene's faces (-1: 16 for a box of what was observed, else 0; as --border).");

  py::class_<Reconstruction>(m, "Reconstruction", "A scene reconstructed by a model.")
      .def_property_readonly("grid", [](const Reconstruction& r) { return r.run.reconstruction.grid; })
      .def_property_readonly("border", [](const Reconstruction& r) { return r.run.reconstruction.border_voxels; },
                             "Unobserved voxels the network saw past the scene's faces.")
      .def_property_readonly("classes", [](const Reconstruction& r) { return r.labels.classes; })
      .def_property_readonly("labels", [](py::object self) {
        auto& r = self.cast<Reconstruction&>().run.reconstruction;
        return volumeView(r.labels.labels, r.grid, self);
      }, "uint8 [z, y, x]: argmax of the probabilities (free space K − 1).")
      .def_property_readonly("label_volume", [](py::object self) {
        return py::cast(self.cast<Reconstruction&>().run.reconstruction.labels, py::return_value_policy::reference_internal, self);
      })
      .def_property_readonly("probabilities", [](py::object self) {
        auto& r = self.cast<Reconstruction&>().run.reconstruction;
        return volumeView(r.probabilities, r.grid, self, r.num_labels);
      }, "float32 [z, y, x, K].")
      .def_property_readonly("confidences", [](py::object self) {
        auto& r = self.cast<Reconstruction&>();
        py::dict out;
        for (size_t s = 0; s < r.run.reconstruction.confidences.size(); ++s)
          out[py::str(r.sensors[s])] = volumeView(r.run.reconstruction.confidences[s], r.run.reconstruction.grid, self);
        return out;
      }, "{sensor: float32 [z, y, x]} per-voxel confidences of a learned model (0 where unobserved); {} otherwise.")
      .def_property_readonly("observed", [](const Reconstruction& r) {
        std::vector<uint8_t> o;
        for (float c : r.run.input->totalCount()) o.push_back(c > 0);
        return volumeCopy(o, r.run.input->grid());
      }, "uint8 [z, y, x]: 1 where any sensor observed the voxel.")
      .def("class_meshes", [](const Reconstruction& r) {
        const nn::Reconstruction& x = r.run.reconstruction;
        return meshDict(mesh::probabilityClassSurfaces(x.probabilities, x.labels, r.labels), r.labels);
      }, "{class: (vertices, faces, colours)}: one watertight mesh per class present.");

  m.def("evaluate",
        [](py::object result, const core::Dataset& ds, double threshold, size_t samples, uint64_t seed) {
          pipeline::EvaluationOptions o;
          o.threshold_m = threshold;
          o.samples = samples;
          o.seed = seed;
          const core::LabelVolume* labels = nullptr;
          std::vector<uint8_t> observed;
          core::LabelSet set;
          if (py::isinstance<Reconstruction>(result)) {
            const auto& r = result.cast<const Reconstruction&>();
            labels = &r.run.reconstruction.labels;
            for (float c : r.run.input->totalCount()) observed.push_back(c > 0);
            set = r.labels;
          } else if (py::isinstance<Fusion>(result)) {
            const auto& f = result.cast<const Fusion&>();
            labels = &f.input_labels;
            observed = f.observed;
            set = f.labels;
          } else {
            throw std::invalid_argument("evaluate: pass a Reconstruction or a Fusion");
          }
          py::gil_scoped_release release;
          const pipeline::Evaluation e = pipeline::evaluateLabels(*labels, observed, set, ds, o);
          py::gil_scoped_acquire gil;
          return metricsDict(e);
        },
        py::arg("result"), py::arg("dataset"), py::arg("threshold") = 0.05, py::arg("samples") = 200000,
        py::arg("seed") = 0,
        "Scores a Reconstruction or Fusion against the dataset's ground truth: the keys of `semfuse eval`'s "
        "metrics.json (sa, fa, sa_observed, completion_tp_rate, surface_distance_vox, miou, classes, the "
        "*_visible scores where the dataset has its visibility mask, mesh).");

  m.def("set_threads", &nn::setComputeThreads, py::arg("n"), "Compute threads of the networks (n <= 0: all cores).");
}

}  // namespace semfuse::python
