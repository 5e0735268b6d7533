// Thin host adapter: CMeshO + vertex selection -> lexfilter::ClosedInput,
// ClosedResult -> a new layer, a log and PyMeshLab's measures dict. No
// algorithm lives here (shared/DESIGN.md §8); the Python binding does the
// same conversion from NumPy.
#include "filter_lexfilter.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <QFile>
#include <QFileInfo>
#include <QXmlStreamReader>

#include "lexfilter/closed.hpp"
#include "lexfilter/errors.hpp"
// the open pipeline: CMake defines LEXFILTER_ENGINE_HAS_OPEN when the engine
// has its implementation (engine/src/open.cpp), not only the header
#ifdef LEXFILTER_ENGINE_HAS_OPEN
#include "lexfilter/open.hpp"
#endif
// the engine's seed sources (automatic, normals, outside-only: seeds.hpp)
#if __has_include("lexfilter/seeds.hpp")
#define LEXFILTER_ENGINE_HAS_SEEDS 1
#endif
#include "lexfilter/selection.hpp"
#include "lexfilter/version.hpp"
#include "manifest_generated.h"

namespace {

using lexfilter_manifest::Filter;
using lexfilter_manifest::Param;
using lexfilter_manifest::ParamType;

const Filter& spec(compat::FilterId id) { return lexfilter_manifest::filters().at(id); }

const Param& param(compat::FilterId id, const char* name) {
  for (const Param& p : spec(id).parameters)
    if (std::string(p.name) == name) return p;
  throw std::logic_error(std::string("plugin_manifest.json has no parameter ") + name);
}

// the value name of an enum parameter (the manifest's spelling)
std::string enumValue(compat::FilterId id, const RichParameterList& par, const char* name) {
  const Param& p = param(id, name);
  const int index = par.getEnum(name);
  if (index < 0 || index >= int(p.values.size()))
    throw std::invalid_argument(std::string("parameter '") + name + "': " +
                                std::to_string(index) + " is not an index of its " +
                                std::to_string(p.values.size()) + " values");
  return p.values[index];
}

// A user-facing failure: the message names the filter.
[[noreturn]] void fail(compat::FilterId id, const std::string& message) {
  throw std::runtime_error(std::string(spec(id).display_name) + ": " + message);
}

std::string quoted(const QString& s) { return "'" + s.toStdString() + "'"; }

// Active points of a MeshLab PickPoints file; names starting with "out"
// (any case) are outside seeds, the others inside (lexfilter/io/_pickpoints.py).
void readPickPoints(const QString& path, std::vector<double>& inside,
                    std::vector<double>& outside, std::vector<double>* in_order = nullptr) {
  QFile file(path);
  if (!file.open(QIODevice::ReadOnly))
    throw lexfilter::SeedError("cannot open the PickPoints file " + quoted(path));
  QXmlStreamReader xml(&file);
  int index = 0;
  bool root = false;
  while (!xml.atEnd()) {
    if (xml.readNext() != QXmlStreamReader::StartElement) continue;
    if (!root) {
      if (xml.name() != QLatin1String("PickedPoints"))
        throw lexfilter::SeedError(quoted(path) + " is not a PickPoints file (root element " +
                                   quoted(xml.name().toString()) + ")");
      root = true;
      continue;
    }
    if (xml.name() != QLatin1String("point")) continue;
    const QXmlStreamAttributes a = xml.attributes();
    const int i = index++;
    if (a.value("active").trimmed() == QLatin1String("0")) continue;
    double xyz[3];
    const char* axes[3] = {"x", "y", "z"};
    for (int k = 0; k < 3; ++k) {
      bool ok = false;
      xyz[k] = a.value(axes[k]).toDouble(&ok);
      if (!ok || !std::isfinite(xyz[k]))
        throw lexfilter::SeedError("PickPoints file " + quoted(path) + ": point " +
                                   std::to_string(i) + " has no finite numeric x, y, z");
    }
    const bool out = a.value("name").trimmed().toString().toLower().startsWith("out");
    (out ? outside : inside).insert((out ? outside : inside).end(), xyz, xyz + 3);
    if (in_order != nullptr) in_order->insert(in_order->end(), xyz, xyz + 3);
  }
  if (xml.hasError())
    throw lexfilter::SeedError("PickPoints file " + quoted(path) + ": " +
                               xml.errorString().toStdString());
  if (!root) throw lexfilter::SeedError(quoted(path) + " is not a PickPoints file (empty)");
}

// PyMeshLab's native filters return counts as QVariant(int), which it turns
// into Python ints; faces index int32, so every count fits
QVariant count(std::int64_t n) {
  if (n < INT32_MIN || n > INT32_MAX) throw std::overflow_error("count beyond int32");
  return QVariant(int(n));
}

// The live (not deleted) vertices of a layer, row-major, and whether each is
// selected: vertex k of a new layer is the k-th live one.
// The keys both filters return, named as PyMeshLab's get_topological_measures
// names them where it has them, for a new layer of n_live vertices.
compat::Measures topologyMeasures(const lexfilter::Topology& t, std::size_t n_live,
                                  std::int64_t points_used) {
  compat::Measures m;
  m["vertices_number"] = count(std::int64_t(n_live));
  m["faces_number"] = count(t.n_faces);
  m["edges_number"] = count(t.n_edges);
  m["boundary_edges"] = count(t.boundary_edges);
  m["connected_components_number"] = count(t.connected_components);
  m["is_mesh_two_manifold"] = QVariant(t.two_manifold);
  m["non_two_manifold_edges"] = count(t.non_manifold_edges);
  m["non_two_manifold_vertices"] = count(t.non_manifold_vertices);
  m["unreferenced_vertices"] = count(std::int64_t(n_live) - points_used);
  m["is_watertight"] = QVariant(t.watertight);
  m["euler_characteristic"] = count(t.euler_characteristic);
  m["points_used"] = count(points_used);
  return m;
}

void liveVertices(const CMeshO& cloud, std::vector<double>& live, std::vector<bool>& selected) {
  live.reserve(3 * std::size_t(cloud.vn));
  for (const auto& v : cloud.vert) {
    if (v.IsD()) continue;
    for (int k = 0; k < 3; ++k) live.push_back(double(v.cP()[k]));
    selected.push_back(v.IsS());
  }
}

// MeshLab's progress callback as the engine's Progress (MeshLab's callbacks
// report, they do not cancel: their return value is ignored)
lexfilter::Progress engineProgress(vcg::CallBackPos* cb) {
  return [cb](const char* stage, double fraction) {
    if (cb != nullptr) cb(int(100.0 * fraction), stage);
    return true;
  };
}

// A new layer of every live vertex and the engine's faces. A face indexes
// the points the engine was given: point p is live vertex rows[p], or p
// itself when rows is empty (every live vertex was given).
void addResultLayer(MeshDocument& md, const QString& name, const std::vector<double>& live,
                    const std::vector<std::int32_t>& faces, const std::vector<std::int32_t>& rows) {
  const std::size_t n_live = live.size() / 3, n_faces = faces.size() / 3;
  compat::addLayer(md, name, [&](CMeshO& out) {
    auto vi = vcg::tri::Allocator<CMeshO>::AddVertices(out, n_live);
    for (std::size_t i = 0; i < n_live; ++i, ++vi)
      vi->P() = CMeshO::CoordType(Scalarm(live[3 * i]), Scalarm(live[3 * i + 1]),
                                  Scalarm(live[3 * i + 2]));
    auto fi = vcg::tri::Allocator<CMeshO>::AddFaces(out, n_faces);
    for (std::size_t f = 0; f < n_faces; ++f, ++fi)
      for (int k = 0; k < 3; ++k) {
        const std::int32_t p = faces[3 * f + k];
        fi->V(k) = &out.vert[rows.empty() ? std::size_t(p) : std::size_t(rows[p])];
      }
  });
}

}  // namespace

LexfilterPlugin::LexfilterPlugin() {
  // the ids are indices into the manifest: fail loudly at load time if the
  // manifest's order ever changes
  if (std::string(spec(CLOSED).display_name) != "Lexicographic closed reconstruction" ||
      std::string(spec(OPEN).display_name) != "Lexicographic open patch")
    throw std::logic_error("plugin_manifest.json: filters are not in the order the plugin expects");
  registerFilters(this, {CLOSED, OPEN});
}

QString LexfilterPlugin::pluginName() const { return "FilterLexfilter"; }

QString LexfilterPlugin::filterName(compat::FilterId id) const {
  return QString::fromUtf8(spec(id).display_name);
}

QString LexfilterPlugin::pythonName(compat::FilterId id) const {
  return QString::fromUtf8(spec(id).python_name);
}

QString LexfilterPlugin::filterInfo(compat::FilterId id) const {
  // MeshLab shows filter info as rich text: the manifest's "<layer>" must not
  // become a tag
  const Filter& f = spec(id);
  const auto html = [](const char* text) { return QString::fromUtf8(text).toHtmlEscaped(); };
  return html(f.description) + "<br><br><b>Requires:</b> " + html(f.requires_) +
         "<br><b>Adds:</b> " + html(f.adds) + "<br><br>lexfilter engine " +
         html(lexfilter::engine_version());
}

compat::MeshLabClass LexfilterPlugin::filterClass(compat::FilterId) const {
  return compat::Interface::Remeshing;
}

void LexfilterPlugin::fillParameters(compat::FilterId id, const MeshModel& mesh,
                                     const MeshDocument* doc, RichParameterList& out) {
  const double diag = mesh.cm.bbox.IsNull() ? 1.0 : double(mesh.cm.bbox.Diag());
  for (const Param& p : spec(id).parameters) {
    const QString name = QString::fromUtf8(p.name);
    const QString label = QString::fromUtf8(p.label);
    const QString tip = QString::fromUtf8(p.description);
    switch (p.type) {
      case ParamType::Enum: {
        QStringList values;
        for (const char* v : p.values) values << QString::fromUtf8(v);
        out.addParam(RichEnum(name, p.default_index, values, label, tip));
        break;
      }
      case ParamType::String:
        out.addParam(RichString(name, QString::fromUtf8(p.default_string), label, tip));
        break;
      case ParamType::Float:
        out.addParam(RichFloat(name, Scalarm(p.default_number), label, tip));
        break;
      case ParamType::Bool:
        out.addParam(RichBool(name, p.default_bool, label, tip));
        break;
      case ParamType::Int:
        out.addParam(RichInt(name, int(p.default_number), label, tip));
        break;
      case ParamType::AbsPerc:
        compat::addAbsPerc(out, name, p.default_number, diag, label, tip);
        break;
      case ParamType::Mesh:
        compat::addMesh(out, name, mesh, doc, label, tip);
        break;
    }
  }
}

compat::Measures LexfilterPlugin::run(compat::FilterId id, MeshDocument& md,
                                      const RichParameterList& par, vcg::CallBackPos* cb) {
  if (md.mm() == nullptr) fail(id, "the document has no layer; load a point cloud first");
  try {
    return id == CLOSED ? runClosed(md, par, cb) : runOpen(md, par, cb);
  } catch (const lexfilter::Error& e) {
    fail(id, e.what());
  }
}

compat::Measures LexfilterPlugin::runClosed(MeshDocument& md, const RichParameterList& par,
                                            vcg::CallBackPos* cb) {
  MeshModel& layer = *md.mm();
  const CMeshO& cloud = layer.cm;
  const std::string source = enumValue(CLOSED, par, "seedsource");
  const std::string backend = enumValue(CLOSED, par, "backend");
  if (backend == "qhull")
    fail(CLOSED, "backend='qhull' is the Python package's SciPy fallback; the native plugin "
                 "triangulates with CGAL: use backend='auto' or 'cgal'");
#ifndef LEXFILTER_ENGINE_HAS_SEEDS
  if (source == "normals")
    fail(CLOSED, "seedsource='normals' is not available in the native plugin yet (the engine "
                 "takes no normals); use 'selection', 'pickpoints' or 'automatic'");
#endif

  // live vertices in order: vertex k of the new layer is the k-th live one
  std::vector<double> live;
  std::vector<bool> selected;
  liveVertices(cloud, live, selected);
  const std::size_t n_live = selected.size();

  lexfilter::ClosedInput input;
  input.min_persistence = par.getFloat("minpersistence");
  input.make_manifold = par.getBool("makemanifold");
  input.insert_skipped_points = par.getBool("insertskippedpoints");

  // the points handed to the engine and, for each, its live index
  std::vector<double> points;
  std::vector<std::int32_t> keep;
  std::size_t n_markers = 0;
  if (source == "selection") {
    const bool inside = enumValue(CLOSED, par, "selectionside") == "inside";
    std::vector<double>& markers = inside ? input.inside : input.outside;
    for (std::size_t i = 0; i < n_live; ++i) {
      const double* p = &live[3 * i];
      if (selected[i]) {
        markers.insert(markers.end(), p, p + 3);
      } else {
        points.insert(points.end(), p, p + 3);
        keep.push_back(std::int32_t(i));
      }
    }
    n_markers = markers.size() / 3;
    if (n_markers == 0)
      fail(CLOSED, "seedsource='selection' but layer " + quoted(layer.label()) +
                       " has no selected vertex; select the seed markers first");
  } else if (source == "selectedpart") {
    // the selection is a part of the object: it stays in the cloud, and the
    // engine places the part's seed (lexfilter/selection.hpp), as the Python API does
    points = live;
    std::vector<std::int32_t> part;
    for (std::size_t i = 0; i < n_live; ++i)
      if (selected[i]) part.push_back(std::int32_t(i));
    if (part.empty())
      fail(CLOSED, "seedsource='selectedpart' but layer " + quoted(layer.label()) +
                       " has no selected vertex; select a part of the object first (e.g. a "
                       "rectangle across a limb)");
    const std::array<double, 3> seed =
        lexfilter::selected_part_seed(live.data(), n_live, part.data(), part.size());
    const bool inside = enumValue(CLOSED, par, "selectionside") == "inside";
    (inside ? input.inside : input.outside).assign(seed.begin(), seed.end());
    n_markers = part.size();
    logLine("selected part: " + std::to_string(part.size()) + " vertices, seed (" +
            std::to_string(seed[0]) + ", " + std::to_string(seed[1]) + ", " +
            std::to_string(seed[2]) + ") " + (inside ? "inside" : "outside"));
  } else {
    points = live;
    if (source == "pickpoints") {
      QString path = par.getString("ppfile");
      if (path.isEmpty()) {
        // MeshLab's PickPoints tool saves '<scan>_picked_points.pp' next to the scan
        const QFileInfo scan(layer.fullName());
        if (layer.fullName().isEmpty())
          fail(CLOSED, "'ppfile' is empty and layer " + quoted(layer.label()) +
                           " has no file name to find '<scan>_picked_points.pp' next to; "
                           "give the path of the PickPoints file");
        path = scan.path() + "/" + scan.completeBaseName() + "_picked_points.pp";
      }
      readPickPoints(path, input.inside, input.outside);
      if (input.inside.empty())
        fail(CLOSED, "the PickPoints file " + quoted(path) + " has no active inside point "
                     "(every name starts with 'out'); name at least one point otherwise");
    }
  }
  input.points = points.data();
  input.n_points = points.size() / 3;
#ifdef LEXFILTER_ENGINE_HAS_SEEDS
  // as the Python filter chooses: normals when asked, the persistence voids
  // when asked, else the markers with automatic inside seeds (the labelling
  // with its persistence fallbacks, seeds.hpp) when no marker is inside
  std::vector<double> normals;
  if (source == "normals") {
    bool any = false;
    for (const auto& v : cloud.vert) {
      if (v.IsD()) continue;
      for (int k = 0; k < 3; ++k) {
        normals.push_back(double(v.cN()[k]));
        any = any || normals.back() != 0.0;
      }
    }
    if (!any)
      fail(CLOSED, "seedsource='normals' but layer " + quoted(layer.label()) + " has no vertex "
                   "normals; compute them (Normals, Curvatures and Orientation > Compute normals "
                   "for point sets) first");
    input.normals = normals.data();
    input.seeds = "normals";
  } else if (source == "persistence") {
    input.seeds = "persistence";
  } else if (input.inside.empty()) {
    input.seeds = "labelling";
  } else {
    input.seeds = "explicit";
  }
#endif

  const lexfilter::ClosedResult result = lexfilter::reconstruct_closed(input, engineProgress(cb));
  const lexfilter::Topology& t = result.topology;
  const std::size_t n_faces = result.faces.size() / 3;
  for (std::int32_t f : result.faces)
    if (f < 0 || std::size_t(f) >= input.n_points)
      throw std::logic_error("engine returned a face index outside the input points");

  const QString name = layer.label() + " lexicographic closed";
  addResultLayer(md, name, live, result.faces, keep);

  const double share = input.n_points ? double(result.points_used) / double(input.n_points) : 0.0;
  logLine("Lexicographic closed reconstruction: " + std::to_string(n_faces) + " faces on " +
          std::to_string(result.points_used) + " of " + std::to_string(input.n_points) +
          " points, new layer " + quoted(name));
  logLine("seeds (" + source + "): " + std::to_string(result.inside_seeds) + " inside, " +
          std::to_string(result.outside_seeds) + " outside tetrahedra; " + result.seed_message);
  logLine("topology: " + std::string(t.watertight ? "watertight" : "not watertight") +
          ", genus " + (t.genus >= 0 ? std::to_string(t.genus) : std::string("undefined")) +
          ", " + std::to_string(t.non_manifold_edges) + " non-manifold edges, " +
          std::to_string(t.non_manifold_vertices) + " non-manifold vertices, " +
          std::to_string(t.boundary_edges) + " boundary edges");
  for (const std::string& w : result.seeds.warnings) logLine("warning: " + w);
  if (result.points_dropped > 0)
    logLine(std::to_string(result.points_dropped) + " duplicate points merged");
  const double min_share = par.getFloat("minpointshare");
  if (share < min_share)
    logLine("warning: only " + std::to_string(int(100.0 * share)) + " % of the points lie on "
            "the surface (minpointshare " + std::to_string(int(100.0 * min_share)) +
            " %): wrong seeds or an open scan?");

  // keys of PyMeshLab's get_topological_measures where one exists; numbers
  // and bools only (PyMeshLab 2025.7 drops QString values from the dict:
  // the seed source and message are in the log)
  compat::Measures m = topologyMeasures(t, n_live, result.points_used);
  m["genus"] = count(t.genus);
  m["point_share"] = QVariant(share);
  m["n_dropped_points"] = count(result.points_dropped);
  m["seed_markers"] = count(std::int64_t(n_markers));
  m["inside_seeds"] = count(result.inside_seeds);
  m["outside_seeds"] = count(result.outside_seeds);
  // the labelling used although unsure (the text is in the log)
  m["seed_warnings"] = count(std::int64_t(result.seeds.warnings.size()));
  return m;
}

#ifdef LEXFILTER_ENGINE_HAS_OPEN
namespace {

// The nearest live vertex of each point (rows of xyz), refused beyond `snap`:
// the Python filter's snapping (lexfilter/meshlab/_filters.py), brute force
// over the few points of a polyline.
std::vector<std::int64_t> snapToCloud(const std::vector<double>& live, const double* xyz,
                                      std::size_t k, double snap, const std::string& what) {
  const std::size_t n = live.size() / 3;
  std::vector<std::int64_t> out(k);
  for (std::size_t i = 0; i < k; ++i) {
    double best = INFINITY;
    for (std::size_t j = 0; j < n; ++j) {
      double d2 = 0.0;
      for (int c = 0; c < 3; ++c) d2 += (live[3 * j + c] - xyz[3 * i + c]) * (live[3 * j + c] - xyz[3 * i + c]);
      if (d2 < best) best = d2, out[i] = std::int64_t(j);
    }
    if (std::sqrt(best) > snap)
      throw lexfilter::BoundaryError(what + " point " + std::to_string(i) + " is " +
                                     std::to_string(std::sqrt(best)) + " from the nearest cloud "
                                     "vertex, farther than snapdistance=" + std::to_string(snap) +
                                     "; pick points on the cloud or raise snapdistance");
  }
  return out;
}

double bboxDiagonal(const std::vector<double>& live) {
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (std::size_t i = 0; i < live.size(); ++i) {
    lo[i % 3] = std::min(lo[i % 3], live[i]);
    hi[i % 3] = std::max(hi[i % 3], live[i]);
  }
  return std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                   (hi[2] - lo[2]) * (hi[2] - lo[2]));
}

}  // namespace

compat::Measures LexfilterPlugin::runOpen(MeshDocument& md, const RichParameterList& par,
                                          vcg::CallBackPos* cb) {
  MeshModel& layer = *md.mm();
  const std::string source = enumValue(OPEN, par, "boundarysource");
  if (enumValue(OPEN, par, "backend") == "qhull")
    fail(OPEN, "backend='qhull' is the Python package's SciPy fallback; the native plugin "
               "triangulates with CGAL: use backend='auto' or 'cgal'");
  std::vector<double> live;
  std::vector<bool> selected;
  liveVertices(layer.cm, live, selected);
  const std::size_t n_live = selected.size();
  const double snap_given = par.getAbsPerc("snapdistance");
  const double snap = snap_given > 0 ? snap_given : 0.01 * bboxDiagonal(live);

  lexfilter::OpenInput input;
  input.points = live.data();
  input.n_points = n_live;
  std::vector<double> region_points;   // selectedregion: the region's points only
  std::vector<std::int32_t> region;    // and their live indices, ascending
  std::vector<std::int64_t> picked;
  if (source == "selection" || source == "selectedregion") {
    for (std::size_t i = 0; i < n_live; ++i)
      if (selected[i]) region.push_back(std::int32_t(i));
    if (region.empty())
      fail(OPEN, "boundarysource='" + source + "' but layer " + quoted(layer.label()) +
                     " has no selected vertex; select the " +
                     (source == "selection" ? "boundary vertices" : "patch region") + " first");
    if (source == "selection") {
      input.boundary_vertices.assign(region.begin(), region.end());
      region.clear();
    } else {
      // the region's outer ring bounds a patch of the region's own points
      // (lexfilter/selection.hpp), as reconstruct_open(points, region=) does
      const lexfilter::RegionRing ring =
          lexfilter::selected_region_ring(live.data(), n_live, region.data(), region.size());
      for (std::int32_t i : region)
        region_points.insert(region_points.end(), &live[3 * std::size_t(i)], &live[3 * std::size_t(i)] + 3);
      std::vector<std::int64_t> cycle;
      for (std::int32_t v : ring.ring)
        cycle.push_back(std::lower_bound(region.begin(), region.end(), v) - region.begin());
      cycle.push_back(cycle.front());
      input.boundary.push_back(std::move(cycle));
      input.points = region_points.data();
      input.n_points = region.size();
      logLine("selected region: " + std::to_string(region.size()) + " vertices, outer ring of " +
              std::to_string(ring.ring.size()) + " (" + std::to_string(ring.dug) +
              " triangles dug beyond the convex hull)");
    }
  } else if (source == "pickpoints") {
    const QString path = par.getString("ppfile");
    if (path.isEmpty())
      fail(OPEN, "'ppfile' is empty: give the path of the PickPoints file");
    std::vector<double> inside, outside, all;
    readPickPoints(path, inside, outside, &all);
    picked = snapToCloud(live, all.data(), all.size() / 3, snap, "PickPoints");
    picked.push_back(picked.front());  // picked in order, closed implicitly
    input.boundary.push_back(picked);
  } else {  // edgelayer
    MeshModel* edges = compat::meshParam(md, par, "boundarymesh");
    if (edges == nullptr || edges->cm.en == 0)
      fail(OPEN, "boundarysource='edgelayer' needs 'boundarymesh', a layer with edges");
    std::vector<double> xyz;
    std::vector<std::int64_t> index(edges->cm.vert.size(), -1);
    for (std::size_t i = 0; i < edges->cm.vert.size(); ++i) {
      const auto& v = edges->cm.vert[i];
      if (v.IsD()) continue;
      index[i] = std::int64_t(xyz.size() / 3);
      for (int k = 0; k < 3; ++k) xyz.push_back(double(v.cP()[k]));
    }
    const std::vector<std::int64_t> snapped = snapToCloud(
        live, xyz.data(), xyz.size() / 3, snap, "layer " + std::to_string(edges->id()));
    for (const auto& e : edges->cm.edge) {
      if (e.IsD()) continue;
      for (int k = 0; k < 2; ++k)
        input.boundary_edges.push_back(
            snapped[std::size_t(index[vcg::tri::Index(edges->cm, e.cV(k))])]);
    }
  }
  if (enumValue(OPEN, par, "complex") == "cech") {
    input.complex = lexfilter::OpenComplex::cech;
    input.radius = par.getAbsPerc("radius");
    if (!(input.radius > 0))
      fail(OPEN, "complex='cech' needs a radius > 0 (there is no automatic Cech radius); "
                 "give 'radius'");
  }
  const lexfilter::OpenResult result = lexfilter::reconstruct_open(input, engineProgress(cb));
  const QString name = layer.label() + " lexicographic open";
  addResultLayer(md, name, live, result.faces, region);
  const lexfilter::Topology& t = result.topology;
  logLine("Lexicographic open patch: " + result.message + "; new layer " + quoted(name));
  logLine("topology: " + std::to_string(t.boundary_loops) + " boundary loop(s), " +
          std::to_string(t.boundary_edges) + " boundary edges, Euler characteristic " +
          std::to_string(t.euler_characteristic) + ", " + std::to_string(t.non_manifold_edges) +
          " non-manifold edges, " + std::to_string(t.non_manifold_vertices) +
          " non-manifold vertices");
  compat::Measures m = topologyMeasures(t, n_live, result.points_used);
  m["boundary_loops"] = count(t.boundary_loops);
  m["boundary_cycle_edges"] = count(std::int64_t(result.boundary_edges.size() / 2));
  m["routed_segments"] = count(std::int64_t(result.routed.size()));
  return m;
}
#else
compat::Measures LexfilterPlugin::runOpen(MeshDocument&, const RichParameterList&,
                                          vcg::CallBackPos*) {
  fail(OPEN, "not available in this build yet: the native engine has no reconstruct_open; "
             "use lexfilter.reconstruct_open (Python) meanwhile");
}
#endif

MESHLAB_PLUGIN_NAME_EXPORTER(LexfilterPlugin)
