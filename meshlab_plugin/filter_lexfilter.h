// The lexfilter MeshLab filter plugin: "Lexicographic closed reconstruction"
// and "Lexicographic open patch" under Filters > Remeshing, Simplification and
// Reconstruction. One source for both hosts; what differs lives in compat.h,
// filters and parameters come from plugin_manifest.json (manifest_generated.h).
#pragma once

#include <QObject>

#include "compat.h"

class LexfilterPlugin : public QObject, public compat::FilterBase {
  Q_OBJECT
  MESHLAB_PLUGIN_IID_EXPORTER(LEXFILTER_FILTER_IID)
  Q_INTERFACES(LEXFILTER_FILTER_INTERFACE)

 public:
  // indices into lexfilter_manifest::filters(), checked at start-up
  enum FilterIds { CLOSED = 0, OPEN = 1 };

  LexfilterPlugin();

  using compat::Interface::filterInfo;  // keep the QAction overloads visible
  using compat::Interface::filterName;

  QString pluginName() const override;
  QString filterName(compat::FilterId id) const override;
  QString filterInfo(compat::FilterId id) const override;

 protected:
  void fillParameters(compat::FilterId id, const MeshModel& mesh, const MeshDocument* doc,
                      RichParameterList& out) override;
  compat::Measures run(compat::FilterId id, MeshDocument& md, const RichParameterList& par,
                       vcg::CallBackPos* cb) override;
  compat::MeshLabClass filterClass(compat::FilterId id) const override;
  QString pythonName(compat::FilterId id) const override;

 private:
  compat::Measures runClosed(MeshDocument& md, const RichParameterList& par,
                             vcg::CallBackPos* cb);
  compat::Measures runOpen(MeshDocument& md, const RichParameterList& par,
                           vcg::CallBackPos* cb);
};
