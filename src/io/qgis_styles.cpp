#include "qgis_styles.hpp"

#include <cstdio>
#include <utility>
#include <vector>

namespace lava::gis {
namespace {

struct Category {
  std::string value, label, fill, outline;  ///< fill and outline as QGIS "r,g,b,a"
  double outline_width;                     ///< [mm]
};

/// A QGIS symbol layer's properties, written both as <Option> (QGIS >= 3.26) and <prop> (older) elements.
std::string props(const std::vector<std::pair<std::string, std::string>>& kv) {
  std::string opt = "<Option type=\"Map\">", prop;
  for (const auto& [k, v] : kv) {
    opt += "<Option name=\"" + k + "\" type=\"QString\" value=\"" + v + "\"/>";
    prop += "<prop k=\"" + k + "\" v=\"" + v + "\"/>";
  }
  return opt + "</Option>" + prop;
}

std::string fillSymbol(const std::string& name, const Category& c) {
  return "<symbol type=\"fill\" name=\"" + name + "\" alpha=\"1\" clip_to_extent=\"1\" force_rhr=\"0\">"
         "<layer class=\"SimpleFill\" enabled=\"1\" pass=\"0\" locked=\"0\">" +
         props({{"color", c.fill}, {"outline_color", c.outline}, {"outline_style", "solid"},
                {"outline_width", std::to_string(c.outline_width)}, {"outline_width_unit", "MM"},
                {"style", c.fill.empty() ? "no" : "solid"}}) +
         "</layer></symbol>";
}

std::string qgis(const std::string& renderer) {
  return "<!DOCTYPE qgis PUBLIC 'http://mrcc.com/qgis.dtd' 'SYSTEM'>\n<qgis version=\"3.28.0\" "
         "styleCategories=\"Symbology\">" + renderer + "</qgis>\n";
}

std::string categorized(const std::string& field, const std::vector<Category>& cats) {
  std::string categories, symbols;
  for (std::size_t i = 0; i < cats.size(); ++i) {
    categories += "<category render=\"true\" symbol=\"" + std::to_string(i) + "\" value=\"" + cats[i].value +
                  "\" label=\"" + cats[i].label + "\"/>";
    symbols += fillSymbol(std::to_string(i), cats[i]);
  }
  return qgis("<renderer-v2 type=\"categorizedSymbol\" attr=\"" + field +
              "\" symbollevels=\"0\" enableorderby=\"0\" forceraster=\"0\"><categories>" + categories +
              "</categories><symbols>" + symbols + "</symbols></renderer-v2>");
}

/// "r,g,b,a" as SLD's #rrggbb and opacity.
std::pair<std::string, std::string> sldColour(const std::string& rgba) {
  int r = 0, g = 0, b = 0, a = 255;
  std::sscanf(rgba.c_str(), "%d,%d,%d,%d", &r, &g, &b, &a);
  char hex[8];
  std::snprintf(hex, sizeof hex, "#%02x%02x%02x", r, g, b);
  return {hex, std::to_string(a / 255.0)};
}

std::string sldDocument(const std::string& layer, const std::string& rules) {
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<StyledLayerDescriptor version=\"1.1.0\" "
         "xmlns=\"http://www.opengis.net/sld\" xmlns:ogc=\"http://www.opengis.net/ogc\" "
         "xmlns:se=\"http://www.opengis.net/se\"><NamedLayer><se:Name>" + layer +
         "</se:Name><UserStyle><se:FeatureTypeStyle>" + rules +
         "</se:FeatureTypeStyle></UserStyle></NamedLayer></StyledLayerDescriptor>\n";
}

std::string sldPolygonRule(const std::string& field, const Category& c, bool numeric) {
  const auto [fill, fill_opacity] = sldColour(c.fill.empty() ? "0,0,0,0" : c.fill);
  const auto [stroke, stroke_opacity] = sldColour(c.outline);
  const std::string op = numeric ? "PropertyIsGreaterThanOrEqualTo" : "PropertyIsEqualTo";
  return "<se:Rule><se:Name>" + c.label + "</se:Name><ogc:Filter><ogc:" + op + "><ogc:PropertyName>" + field +
         "</ogc:PropertyName><ogc:Literal>" + c.value + "</ogc:Literal></ogc:" + op +
         "></ogc:Filter><se:PolygonSymbolizer><se:Fill><se:SvgParameter name=\"fill\">" + fill +
         "</se:SvgParameter><se:SvgParameter name=\"fill-opacity\">" + fill_opacity +
         "</se:SvgParameter></se:Fill><se:Stroke><se:SvgParameter name=\"stroke\">" + stroke +
         "</se:SvgParameter><se:SvgParameter name=\"stroke-opacity\">" + stroke_opacity +
         "</se:SvgParameter></se:Stroke></se:PolygonSymbolizer></se:Rule>";
}

// The PNG map's colours: lava orange over its outline, basalt grey for rock; yellow to dark red by probability.
const std::vector<Category> kInundation = {
    {"flow_field", "flow field", "230,80,20,110", "180,40,0,255", 0.5},
    {"molten", "molten lava at the end", "255,106,0,160", "180,40,0,255", 0.26},
    {"solidified", "solidified lava", "90,80,80,160", "48,40,40,255", 0.26}};
const std::vector<Category> kProbability = {
    {"0.1", "P >= 10%", "255,220,50,64", "200,160,0,255", 0.4},
    {"0.5", "P >= 50%", "240,120,30,96", "200,80,0,255", 0.4},
    {"0.9", "P >= 90%", "200,0,0,128", "140,0,0,255", 0.4}};

}  // namespace

LayerStyle layerStyle(const std::string& layer) {
  LayerStyle s;
  s.name = "lava_forecast " + layer;
  if (layer == "inundation") {
    s.qml = categorized("kind", kInundation);
    std::string rules;
    for (const Category& c : kInundation) rules += sldPolygonRule("kind", c, false);
    s.sld = sldDocument(layer, rules);
  } else if (layer == "inundation_probability") {
    s.qml = categorized("probability_min", kProbability);
    std::string rules;
    for (const Category& c : kProbability) rules += sldPolygonRule("probability_min", c, true);
    s.sld = sldDocument(layer, rules);
  } else if (layer == "isochrones") {
    s.qml = qgis("<renderer-v2 type=\"singleSymbol\" symbollevels=\"0\" enableorderby=\"0\" forceraster=\"0\">"
                 "<symbols><symbol type=\"line\" name=\"0\" alpha=\"1\" clip_to_extent=\"1\" force_rhr=\"0\">"
                 "<layer class=\"SimpleLine\" enabled=\"1\" pass=\"0\" locked=\"0\">" +
                 props({{"line_color", "26,64,153,255"}, {"line_width", "0.5"}, {"line_width_unit", "MM"},
                        {"line_style", "solid"}, {"capstyle", "round"}, {"joinstyle", "round"}}) +
                 "</layer></symbol></symbols></renderer-v2>");
    s.sld = sldDocument(layer,
                        "<se:Rule><se:Name>isochrone</se:Name><se:LineSymbolizer><se:Stroke><se:SvgParameter "
                        "name=\"stroke\">#1a4099</se:SvgParameter><se:SvgParameter name=\"stroke-width\">2"
                        "</se:SvgParameter></se:Stroke></se:LineSymbolizer><se:TextSymbolizer><se:Label>"
                        "<ogc:PropertyName>label</ogc:PropertyName></se:Label><se:LabelPlacement><se:LinePlacement/>"
                        "</se:LabelPlacement></se:TextSymbolizer></se:Rule>");
  } else if (layer == "vents") {
    s.qml = qgis("<renderer-v2 type=\"singleSymbol\" symbollevels=\"0\" enableorderby=\"0\" forceraster=\"0\">"
                 "<symbols><symbol type=\"marker\" name=\"0\" alpha=\"1\" clip_to_extent=\"1\" force_rhr=\"0\">"
                 "<layer class=\"SimpleMarker\" enabled=\"1\" pass=\"0\" locked=\"0\">" +
                 props({{"name", "circle"}, {"color", "255,64,0,255"}, {"outline_color", "0,0,0,255"},
                        {"outline_width", "0.4"}, {"size", "3.5"}, {"size_unit", "MM"}}) +
                 "</layer></symbol></symbols></renderer-v2>");
    s.sld = sldDocument(layer,
                        "<se:Rule><se:Name>vent</se:Name><se:PointSymbolizer><se:Graphic><se:Mark><se:WellKnownName>"
                        "circle</se:WellKnownName><se:Fill><se:SvgParameter name=\"fill\">#ff4000</se:SvgParameter>"
                        "</se:Fill><se:Stroke><se:SvgParameter name=\"stroke\">#000000</se:SvgParameter></se:Stroke>"
                        "</se:Mark><se:Size>10</se:Size></se:Graphic></se:PointSymbolizer><se:TextSymbolizer>"
                        "<se:Label><ogc:PropertyName>vent_id</ogc:PropertyName></se:Label></se:TextSymbolizer>"
                        "</se:Rule>");
  }
  return s;
}

}  // namespace lava::gis
