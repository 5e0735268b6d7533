// Everything that differs between the two MeshLab hosts the plugin is built
// for, in one place (MESHLAB_PLUGIN.md, "The plugin interface, by version"):
//
//   LEXFILTER_HOST_2020  Debian bookworm's MeshLab 2020.09 (float):
//                        MeshFilterInterface, errors through errorMessage
//   LEXFILTER_HOST_2025  MeshLab / PyMeshLab 2025.07 (double):
//                        FilterPlugin, errors as MLException
//
// compat::FilterBase implements the host's virtual interface once, on top of
// four host-neutral hooks the filter source (filter_lexfilter.cpp) provides:
// fillParameters, run, filterClass and pythonName. Nothing outside this file
// names a host.
#pragma once

#include <exception>
#include <functional>
#include <map>
#include <string>

#include <QAction>
#include <QString>
#include <QVariant>

#if defined(LEXFILTER_HOST_2020) == defined(LEXFILTER_HOST_2025)
#error "define exactly one of LEXFILTER_HOST_2020, LEXFILTER_HOST_2025 (CMake HOST=2020.09|2025.07)"
#endif

#ifdef LEXFILTER_HOST_2020
#include <common/interfaces.h>
#define LEXFILTER_FILTER_IID MESH_FILTER_INTERFACE_IID
#define LEXFILTER_FILTER_INTERFACE MeshFilterInterface
#else
#include <common/plugins/interfaces/filter_plugin.h>
#include <common/mlexception.h>
#define LEXFILTER_FILTER_IID FILTER_PLUGIN_IID
#define LEXFILTER_FILTER_INTERFACE FilterPlugin
#endif

#include <vcg/complex/allocate.h>

namespace compat {

// what a filter run returns: PyMeshLab's dict (2025.07), the log (both)
using Measures = std::map<std::string, QVariant>;
using FilterId = int;  // FilterIDType (2020.09) == ActionIDType (2025.07) == int

#ifdef LEXFILTER_HOST_2020
using Interface = MeshFilterInterface;
using MeshLabClass = MeshFilterInterface::FilterClass;
#else
using Interface = FilterPlugin;
using MeshLabClass = FilterPlugin::FilterClass;
#endif

// An absolute length parameter shown with its share of the bounding box
// (RichAbsPerc in 2020.09, RichPercentage in 2025.07; PyMeshLab then takes
// PercentageValue / PureValue).
inline void addAbsPerc(RichParameterList& out, const QString& name, double value, double diag,
                       const QString& label, const QString& tooltip) {
#ifdef LEXFILTER_HOST_2020
  out.addParam(RichAbsPerc(name, float(value), 0.0f, float(diag), label, tooltip));
#else
  out.addParam(RichPercentage(name, Scalarm(value), 0, Scalarm(diag), label, tooltip));
#endif
}

// A layer parameter defaulting to `mesh` (MeshLab's RichMesh always names a
// layer; it cannot hold "none").
inline void addMesh(RichParameterList& out, const QString& name, const MeshModel& mesh,
                    const MeshDocument* doc, const QString& label, const QString& tooltip) {
#ifdef LEXFILTER_HOST_2020
  out.addParam(RichMesh(name, mesh.id(), const_cast<MeshDocument*>(doc), label, tooltip));
#else
  out.addParam(RichMesh(name, mesh.id(), doc, label, tooltip));
#endif
}

// The layer a RichMesh parameter names (nullptr when it names none)
inline MeshModel* meshParam(MeshDocument& md, const RichParameterList& par, const QString& name) {
#ifdef LEXFILTER_HOST_2020
  (void)md;
  return par.getMesh(name);
#else
  return md.getMesh(par.getMeshId(name));
#endif
}

// A new layer named `label`, filled by `fill`, made current; returns it.
inline MeshModel* addLayer(MeshDocument& md, const QString& label,
                           const std::function<void(CMeshO&)>& fill) {
#ifdef LEXFILTER_HOST_2020
  MeshModel* layer = md.addNewMesh("", label, true);
  fill(layer->cm);
  layer->UpdateBoxAndNormals();
#else
  CMeshO mesh;
  fill(mesh);
  MeshModel* layer = md.addNewMesh(mesh, label, true);
  layer->updateBoxAndNormals();
#endif
  md.setCurrentMesh(layer->id());
  return layer;
}

// The host's filter interface, implemented once over host-neutral hooks.
class FilterBase : public Interface {
 public:
  using Interface::ID;

 protected:
  // one action per filter id, named by filterName (the display name)
  void registerFilters(QObject* owner, std::initializer_list<FilterId> ids) {
    for (FilterId id : ids) {
      typeList.push_back(id);
      actionList.push_back(new QAction(filterName(id), owner));
    }
  }
  // the parameters of filter `id` on the current layer `mesh` of `doc`
  virtual void fillParameters(FilterId id, const MeshModel& mesh, const MeshDocument* doc,
                              RichParameterList& out) = 0;
  // runs filter `id`; throws std::exception (its what() is the user's message)
  virtual Measures run(FilterId id, MeshDocument& md, const RichParameterList& par,
                       vcg::CallBackPos* cb) = 0;
  virtual MeshLabClass filterClass(FilterId id) const = 0;
  virtual QString pythonName(FilterId id) const = 0;

  void logLine(const std::string& line) const {
#ifdef LEXFILTER_HOST_2020
    const_cast<FilterBase*>(this)->Log(line);
#else
    log(line);
#endif
  }

 public:
#ifdef LEXFILTER_HOST_2020
  FilterClass getClass(QAction* a) override { return filterClass(ID(a)); }
  FILTER_ARITY filterArity(QAction*) const override { return SINGLE_MESH; }
  int getPreConditions(QAction*) const override { return MeshModel::MM_NONE; }
  int postCondition(QAction*) const override { return MeshModel::MM_NONE; }
  void initParameterSet(QAction* a, MeshDocument& md, RichParameterList& par) override {
    fillParameters(ID(a), *md.mm(), &md, par);
  }
  bool applyFilter(QAction* a, MeshDocument& md, const RichParameterList& par,
                   vcg::CallBackPos* cb) override {
    try {
      run(ID(a), md, par, cb);
      return true;
    } catch (const std::exception& e) {
      // the GUI shows errorMessage when a filter returns false; meshlabserver
      // only says "Problem with filter", so the log carries the reason too
      errorMessage = QString::fromUtf8(e.what());
      Log(GLLogStream::WARNING, e.what());
      return false;
    }
  }
#else
  FilterClass getClass(const QAction* a) const override { return filterClass(ID(a)); }
  FilterArity filterArity(const QAction*) const override { return SINGLE_MESH; }
  int getPreConditions(const QAction*) const override { return MeshModel::MM_NONE; }
  int postCondition(const QAction*) const override { return MeshModel::MM_NONE; }
  QString pythonFilterName(ActionIDType id) const override { return pythonName(id); }
  RichParameterList initParameterList(const QAction* a, const MeshDocument& md) override {
    RichParameterList par;
    fillParameters(ID(a), *md.mm(), &md, par);
    return par;
  }
  std::map<std::string, QVariant> applyFilter(const QAction* a, const RichParameterList& par,
                                              MeshDocument& md, unsigned int& /*postMask*/,
                                              vcg::CallBackPos* cb) override {
    try {
      return run(ID(a), md, par, cb);
    } catch (const MLException&) {
      throw;
    } catch (const std::exception& e) {
      // PyMeshLab raises PyMeshLabException with this text
      throw MLException(QString::fromUtf8(e.what()));
    }
  }
#endif
};

}  // namespace compat
