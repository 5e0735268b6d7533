"""Write the C++ header the plugin takes its filters and parameters from.

``plugin_manifest.json`` is the one description of our filters; the build
runs this script to turn it into ``manifest_generated.h`` (plain constant
data, no MeshLab types), so the plugin cannot drift from the manifest.

Usage: python gen_manifest_header.py plugin_manifest.json OUT.h
"""

import json
import os
import sys

TYPES = {"enum": "Enum", "string": "String", "float": "Float", "bool": "Bool",
         "mesh": "Mesh", "absperc": "AbsPerc", "int": "Int"}


def c_string(text):
    """A C++ string literal holding `text` (UTF-8, escaped)."""
    out = text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
    return f'"{out}"'


def _parameter(p):
    kind = p["type"]
    if kind not in TYPES:
        raise SystemExit(f"gen_manifest_header: parameter {p['name']!r} has unknown type {kind!r}")
    values = p.get("values", [])
    default = p["default"]
    default_index = values.index(default) if kind == "enum" else 0
    number = float(default) if kind in ("float", "absperc", "int", "mesh") else 0.0
    flag = "true" if kind == "bool" and default else "false"
    string = c_string(default) if kind == "string" else '""'
    values_init = "{" + ", ".join(c_string(v) for v in values) + "}"
    return (f"    {{{c_string(p['name'])}, ParamType::{TYPES[kind]}, {c_string(p['label'])},\n"
            f"     {c_string(p['description'])},\n"
            f"     {values_init}, {default_index}, {number!r}, {flag}, {string}}}")


def header(manifest):
    lines = ["// Generated from plugin_manifest.json by gen_manifest_header.py: do not edit.",
             "#pragma once", "", "#include <array>", "#include <vector>", "",
             "namespace lexfilter_manifest {", "",
             "enum class ParamType { Enum, String, Float, Bool, Mesh, AbsPerc, Int };", "",
             "struct Param {",
             "  const char* name;          // MeshLab/PyMeshLab parameter name",
             "  ParamType type;",
             "  const char* label;         // short label of the parameter dialog",
             "  const char* description;   // tooltip and PyMeshLab docstring",
             "  std::vector<const char*> values;  // enum values, in order",
             "  int default_index;         // enum default",
             "  double default_number;     // float / absperc / int / mesh default",
             "  bool default_bool;",
             "  const char* default_string;",
             "};", "",
             "struct Filter {",
             "  const char* python_name;",
             "  const char* display_name;",
             "  const char* description;",
             "  const char* requires_;",
             "  const char* adds;",
             "  const char* returns;",
             "  std::vector<Param> parameters;",
             "};", "",
             f"inline const std::array<Filter, {len(manifest['filters'])}>& filters() {{",
             f"  static const std::array<Filter, {len(manifest['filters'])}> all = {{{{"]
    for f in manifest["filters"]:
        params = ",\n".join(_parameter(p) for p in f["parameters"])
        lines += [f"   {{{c_string(f['python_name'])}, {c_string(f['display_name'])},",
                  f"    {c_string(f['description'])},",
                  f"    {c_string(f['requires'])},",
                  f"    {c_string(f['adds'])},",
                  f"    {c_string(f['returns'])},",
                  "    {", params, "    }},"]
    lines += ["  }};", "  return all;", "}", "", "}  // namespace lexfilter_manifest", ""]
    return "\n".join(lines)


def main(argv):
    src, out = argv[1], argv[2]
    with open(src, encoding="utf-8") as fh:
        text = header(json.load(fh))
    try:
        with open(out, encoding="utf-8") as fh:
            if fh.read() == text:
                return  # unchanged: keep the timestamp, no rebuild
    except FileNotFoundError:
        pass
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    with open(out, "w", encoding="utf-8") as fh:
        fh.write(text)


if __name__ == "__main__":
    main(sys.argv)
