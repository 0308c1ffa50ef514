#include "metrics/report.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "metrics/series.hpp"

namespace semexp::metrics {
namespace {

using OJson = nlohmann::ordered_json;

struct Figure {
  const char* metric;
  const char* title;
  const char* unit;  // as plotted
  double scale;      // SI value * scale = plotted value
  bool share;        // fixed 0..100 % axis
};

// The paper's figures, in the paper's order (Figs. 4-7).
constexpr Figure kFigures[] = {
    {"explored_volume_m3", "Explored volume", "m\u00b3", 1.0, false},
    {"objects_found", "Objects found", "%", 100.0, true},
    {"accuracy_bg_m", "Background accuracy (RMSE)", "cm", 100.0, false},
    {"accuracy_obj_m", "Object accuracy (RMSE)", "cm", 100.0, false},
    {"completeness_bg", "Background completeness (GT vertices within 5 cm)", "%", 100.0, true},
    {"completeness_obj", "Object completeness (GT vertices within 5 cm)", "%", 100.0, true},
    {"observed_bg_within_d_bg", "Background observed from at most d_bg", "%", 100.0, true},
    {"observed_obj_within_d_obj", "Objects observed from at most d_obj", "%", 100.0, true},
};

std::string method_color(const std::string& method, size_t index) {
  if (method == "classic") return "#1f77b4";
  if (method == "semantic") return "#d62728";
  static const char* kPalette[] = {"#2ca02c", "#9467bd", "#ff7f0e", "#8c564b",
                                   "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
  return kPalette[index % (sizeof(kPalette) / sizeof(kPalette[0]))];
}

std::string fmt(double v, int digits = 4) {
  if (!std::isfinite(v)) return "\u2013";
  std::ostringstream s;
  s.precision(digits);
  s << v;
  return s.str();
}

// Coordinates in SVG user units, one decimal.
std::string coord(double v) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(1);
  s << v;
  return s.str();
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

OJson number_or_null(double v) { return std::isfinite(v) ? OJson(v) : OJson(nullptr); }

// Tick positions covering [lo, hi] at a 1-2-5 step.
std::vector<double> ticks(double lo, double hi, int target = 5) {
  std::vector<double> out;
  const double range = hi - lo;
  if (!(range > 0)) return {lo};
  const double raw = range / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * mag;
    if (range / step <= target + 0.5) break;
  }
  for (double t = std::ceil(lo / step - 1e-9) * step; t <= hi + step * 1e-9; t += step) {
    out.push_back(std::abs(t) < step * 1e-9 ? 0.0 : t);
  }
  return out;
}

struct MethodData {
  std::string name;
  std::string color;
  std::vector<const RunSeries*> series;
  std::vector<const RunMetrics*> runs;
};

std::string svg_plot(const Figure& fig, const std::vector<MethodData>& methods,
                     const std::map<std::string, std::map<std::string, Band>>& bands,
                     const std::vector<double>& axis) {
  constexpr double W = 540, H = 320, L = 62, R = 12, T = 30, B = 42;
  const double pw = W - L - R, ph = H - T - B;
  const double t_max = axis.empty() ? 1.0 : std::max(axis.back(), 1e-9);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& m : methods) {
    const Band& b = bands.at(m.name).at(fig.metric);
    for (size_t k = 0; k < b.time_s.size(); ++k) {
      if (b.runs[k] == 0) continue;
      lo = std::min(lo, b.p10[k] * fig.scale);
      hi = std::max(hi, b.p90[k] * fig.scale);
    }
  }
  const bool has_data = std::isfinite(lo);
  if (fig.share) {
    lo = 0;
    hi = 100;
  } else if (!has_data) {
    lo = 0;
    hi = 1;
  } else {
    lo = std::min(lo, 0.0);
    if (!(hi > lo)) hi = lo + 1;
    hi += (hi - lo) * 0.05;
  }
  auto X = [&](double t) { return L + pw * t / t_max; };
  auto Y = [&](double v) { return T + ph * (1.0 - (v - lo) / (hi - lo)); };

  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"plot\" viewBox=\"0 0 " << W << ' ' << H
    << "\" width=\"" << W << "\" height=\"" << H << "\" role=\"img\" aria-label=\""
    << html_escape(fig.title) << "\">\n";
  s << "<rect x=\"" << L << "\" y=\"" << T << "\" width=\"" << pw << "\" height=\"" << ph
    << "\" fill=\"#fff\" stroke=\"#999\"/>\n";
  for (double v : ticks(lo, hi)) {
    s << "<line x1=\"" << L << "\" x2=\"" << L + pw << "\" y1=\"" << coord(Y(v)) << "\" y2=\""
      << coord(Y(v)) << "\" stroke=\"#e4e4e4\"/>"
      << "<text x=\"" << L - 6 << "\" y=\"" << coord(Y(v) + 4)
      << "\" text-anchor=\"end\" class=\"tick\">" << fmt(v) << "</text>\n";
  }
  for (double t : ticks(0, t_max)) {
    s << "<line y1=\"" << T << "\" y2=\"" << T + ph << "\" x1=\"" << coord(X(t)) << "\" x2=\""
      << coord(X(t)) << "\" stroke=\"#e4e4e4\"/>"
      << "<text y=\"" << T + ph + 16 << "\" x=\"" << coord(X(t))
      << "\" text-anchor=\"middle\" class=\"tick\">" << fmt(t) << "</text>\n";
  }
  s << "<text x=\"" << L + pw / 2 << "\" y=\"" << H - 8
    << "\" text-anchor=\"middle\" class=\"label\">time (s)</text>\n";
  s << "<text transform=\"translate(16 " << T + ph / 2
    << ") rotate(-90)\" text-anchor=\"middle\" class=\"label\">" << html_escape(fig.unit)
    << "</text>\n";
  // Bands first, then medians on top.
  for (int pass = 0; pass < 2; ++pass) {
    for (const auto& m : methods) {
      const Band& b = bands.at(m.name).at(fig.metric);
      size_t k = 0;
      while (k < b.time_s.size()) {
        while (k < b.time_s.size() && b.runs[k] == 0) ++k;
        size_t e = k;
        while (e < b.time_s.size() && b.runs[e] > 0) ++e;
        if (e > k) {
          std::ostringstream d;
          if (pass == 0) {
            for (size_t i = k; i < e; ++i) {
              d << (i == k ? "M" : "L") << coord(X(b.time_s[i])) << ' '
                << coord(Y(b.p90[i] * fig.scale));
            }
            for (size_t i = e; i-- > k;) {
              d << 'L' << coord(X(b.time_s[i])) << ' ' << coord(Y(b.p10[i] * fig.scale));
            }
            d << 'Z';
            s << "<path class=\"band\" data-method=\"" << html_escape(m.name) << "\" d=\""
              << d.str() << "\" fill=\"" << m.color
              << "\" fill-opacity=\"0.18\" stroke=\"none\"/>\n";
          } else {
            for (size_t i = k; i < e; ++i) {
              d << (i == k ? "M" : "L") << coord(X(b.time_s[i])) << ' '
                << coord(Y(b.median[i] * fig.scale));
            }
            s << "<path class=\"median\" data-method=\"" << html_escape(m.name) << "\" d=\""
              << d.str() << "\" fill=\"none\" stroke=\"" << m.color << "\" stroke-width=\"2\"/>\n";
          }
        }
        k = e;
      }
    }
  }
  if (!has_data) {
    s << "<text x=\"" << L + pw / 2 << "\" y=\"" << T + ph / 2
      << "\" text-anchor=\"middle\" class=\"nodata\">no data</text>\n";
  }
  // Legend in the top margin, one entry after the other.
  double lx = L;
  for (const auto& m : methods) {
    s << "<rect x=\"" << coord(lx) << "\" y=\"" << 8 << "\" width=\"18\" height=\"10\" fill=\""
      << m.color << "\" fill-opacity=\"0.18\" stroke=\"" << m.color << "\"/>"
      << "<line x1=\"" << coord(lx) << "\" x2=\"" << coord(lx + 18)
      << "\" y1=\"13\" y2=\"13\" stroke=\"" << m.color << "\" stroke-width=\"2\"/>"
      << "<text x=\"" << coord(lx + 24) << "\" y=\"17\" class=\"legend\">" << html_escape(m.name)
      << " (n=" << m.runs.size() << ")</text>\n";
    lx += 24 + 7.0 * double(m.name.size() + 6) + 14;
  }
  s << "</svg>\n";
  return s.str();
}

constexpr const char* kCss =
    R"(body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;margin:16px;color:#222;background:#fafafa}
h1{font-size:22px;margin:0 0 4px}h2{font-size:18px;margin:28px 0 8px;border-bottom:1px solid #ddd;padding-bottom:4px}
h3{font-size:14px;margin:0 0 6px;font-weight:600}.sub{color:#666;font-size:13px}
.grid{display:flex;flex-wrap:wrap;gap:12px}.fig{background:#fff;border:1px solid #ddd;padding:8px;border-radius:4px}
svg.plot{display:block;font-size:11px}svg .tick{fill:#555}svg .label{fill:#333;font-size:12px}svg .legend{fill:#222;font-size:12px}
svg .nodata{fill:#999;font-size:16px}table{border-collapse:collapse;font-size:13px;background:#fff}
th,td{border:1px solid #ddd;padding:4px 8px;text-align:right;vertical-align:top}th{background:#f0f0f0}
td.l,th.l{text-align:left}code,pre{font-family:ui-monospace,Menlo,Consolas,monospace;font-size:12px}
pre{margin:0;max-width:520px;max-height:240px;overflow:auto;white-space:pre-wrap;text-align:left}
.swatch{display:inline-block;width:10px;height:10px;margin-right:4px;border-radius:2px}
td.warn{color:#a40;background:#fff6e8})";

}  // namespace

std::string html_escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

ReportOutput build_report(std::span<const ReportRun> runs, const ReportOptions& options) {
  // Methods in name order, each with its runs in input order. Runs on different scenes are not
  // pooled: with more than one scene, a group is one method on one scene, "method @ scene".
  std::set<std::string> run_scenes;
  for (const auto& r : runs) run_scenes.insert(r.metrics.run.scene);
  std::map<std::string, MethodData> by_name;
  for (const auto& r : runs) {
    const RunInfo& info = r.metrics.run;
    const std::string group =
        run_scenes.size() > 1 ? info.method + " @ " + info.scene : info.method;
    auto& m = by_name[group];
    m.name = group;
    m.series.push_back(&r.metrics.series);
    m.runs.push_back(&r.metrics);
  }
  std::vector<MethodData> methods;
  for (auto& [name, m] : by_name) {
    m.color = method_color(name, methods.size());
    methods.push_back(std::move(m));
  }
  std::vector<const RunSeries*> all_series;
  for (const auto& r : runs) all_series.push_back(&r.metrics.series);
  const std::vector<double> axis = common_time_axis(all_series, options.time_points);

  // Final-value keys: the required ones, then others in order of first appearance.
  std::vector<std::string> final_keys(std::begin(kRequiredFinalKeys), std::end(kRequiredFinalKeys));
  for (const auto& r : runs) {
    for (const auto& [k, v] : r.metrics.final_values) {
      if (std::find(final_keys.begin(), final_keys.end(), k) == final_keys.end()) {
        final_keys.push_back(k);
      }
    }
  }
  // Series metrics: the figures' and every other in any run.
  std::set<std::string> series_keys;
  for (const auto& f : kFigures) series_keys.insert(f.metric);
  for (const auto& r : runs) {
    for (const auto& [k, v] : r.metrics.series.values) series_keys.insert(k);
  }

  std::map<std::string, std::map<std::string, Band>> bands;
  std::map<std::string, std::map<std::string, Summary>> finals;
  for (const auto& m : methods) {
    for (const auto& key : series_keys) bands[m.name][key] = aggregate(m.series, key, axis);
    for (const auto& key : final_keys) {
      std::vector<double> v;
      for (const RunMetrics* r : m.runs) v.push_back(r->final_value(key));
      finals[m.name][key] = summarize(v);
    }
  }

  ReportOutput out;
  // CSV.
  {
    std::ostringstream c;
    c << "section,method,metric,time_s,p10,median,p90,runs\n";
    for (const auto& m : methods) {
      for (const auto& key : series_keys) {
        const Band& b = bands[m.name][key];
        for (size_t k = 0; k < b.time_s.size(); ++k) {
          c << "series," << csv_field(m.name) << ',' << csv_field(key) << ','
            << format_number(b.time_s[k]) << ',' << format_number(b.p10[k]) << ','
            << format_number(b.median[k]) << ',' << format_number(b.p90[k]) << ',' << b.runs[k]
            << '\n';
        }
      }
    }
    for (const auto& m : methods) {
      for (const auto& key : final_keys) {
        const Summary& s = finals[m.name][key];
        c << "final," << csv_field(m.name) << ',' << csv_field(key) << ",," << format_number(s.p10)
          << ',' << format_number(s.median) << ',' << format_number(s.p90) << ',' << s.runs << '\n';
      }
    }
    out.csv = c.str();
  }
  // JSON.
  {
    OJson j = OJson::object();
    j["schema"] = "semexp.report/1";
    j["title"] = options.title;
    j["time_s"] = axis;
    j["methods"] = OJson::array();
    for (const auto& m : methods) j["methods"].push_back(m.name);
    OJson series = OJson::object(), fin = OJson::object();
    for (const auto& m : methods) {
      OJson per = OJson::object();
      for (const auto& key : series_keys) {
        const Band& b = bands[m.name][key];
        OJson p10 = OJson::array(), med = OJson::array(), p90 = OJson::array();
        for (size_t k = 0; k < b.time_s.size(); ++k) {
          p10.push_back(number_or_null(b.p10[k]));
          med.push_back(number_or_null(b.median[k]));
          p90.push_back(number_or_null(b.p90[k]));
        }
        per[key] = {{"p10", p10}, {"median", med}, {"p90", p90}, {"runs", b.runs}};
      }
      series[m.name] = std::move(per);
      OJson f = OJson::object();
      for (const auto& key : final_keys) {
        const Summary& s = finals[m.name][key];
        f[key] = {{"p10", number_or_null(s.p10)},
                  {"median", number_or_null(s.median)},
                  {"p90", number_or_null(s.p90)},
                  {"runs", s.runs}};
      }
      fin[m.name] = std::move(f);
    }
    j["series"] = std::move(series);
    j["final"] = std::move(fin);
    OJson rs = OJson::array();
    for (const auto& r : runs) {
      const RunInfo& i = r.metrics.run;
      rs.push_back({{"source", r.source},
                    {"scene", i.scene},
                    {"method", i.method},
                    {"seed", i.seed},
                    {"version", i.version},
                    {"log_sha256", i.log_sha256},
                    {"log", i.log},
                    {"config", i.config},
                    {"log_warnings", r.metrics.log_warnings}});
    }
    j["runs"] = std::move(rs);
    // Invalid UTF-8 from a file must not throw: replace it.
    out.json = j.dump(1, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
  }
  // HTML.
  {
    std::ostringstream h;
    std::set<std::string> scenes, versions;
    std::set<uint64_t> seeds;
    for (const auto& r : runs) {
      scenes.insert(r.metrics.run.scene);
      versions.insert(r.metrics.run.version);
      seeds.insert(r.metrics.run.seed);
    }
    auto join = [](const auto& set) {
      std::string s;
      for (const auto& x : set) {
        if (!s.empty()) s += ", ";
        if constexpr (std::is_same_v<std::decay_t<decltype(x)>, std::string>) {
          s += x;
        } else {
          s += std::to_string(x);
        }
      }
      return s;
    };
    h << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      << "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
      << "<title>" << html_escape(options.title) << "</title>\n<style>" << kCss
      << "</style>\n</head>\n<body>\n";
    h << "<h1>" << html_escape(options.title) << "</h1>\n<p class=\"sub\">" << runs.size()
      << " runs; methods: ";
    for (size_t i = 0; i < methods.size(); ++i) {
      h << (i ? ", " : "") << "<span class=\"swatch\" style=\"background:" << methods[i].color
        << "\"></span>" << html_escape(methods[i].name) << " (" << methods[i].runs.size() << ")";
    }
    h << "; scenes: " << html_escape(join(scenes)) << "; seeds: " << html_escape(join(seeds))
      << ". Lines: median over runs; bands: 10th to 90th percentile; runs interpolated onto "
         "one time axis, a finished run holds its final value.</p>\n";
    h << "<h2>Over time</h2>\n<div class=\"grid\">\n";
    for (const auto& f : kFigures) {
      h << "<div class=\"fig\" id=\"fig-" << f.metric << "\"><h3>" << html_escape(f.title)
        << "</h3>\n"
        << svg_plot(f, methods, bands, axis) << "</div>\n";
    }
    h << "</div>\n<h2>Final values</h2>\n<table id=\"final\">\n<tr><th class=\"l\">metric</th>";
    for (const auto& m : methods) {
      h << "<th colspan=\"3\"><span class=\"swatch\" style=\"background:" << m.color << "\"></span>"
        << html_escape(m.name) << " (n=" << m.runs.size() << ")</th>";
    }
    h << "</tr>\n<tr><th></th>";
    for (size_t i = 0; i < methods.size(); ++i) h << "<th>p10</th><th>median</th><th>p90</th>";
    h << "</tr>\n";
    for (const auto& key : final_keys) {
      h << "<tr><td class=\"l\"><code>" << html_escape(key) << "</code></td>";
      for (const auto& m : methods) {
        const Summary& s = finals[m.name][key];
        h << "<td>" << fmt(s.p10) << "</td><td>" << fmt(s.median) << "</td><td>" << fmt(s.p90)
          << "</td>";
      }
      h << "</tr>\n";
    }
    h << "</table>\n<p class=\"sub\">SI units: shares 0..1, metres, m\u00b3. "
         "Same numbers: report.csv, report.json.</p>\n";
    h << "<h2>Runs</h2>\n<p class=\"sub\">versions: " << html_escape(join(versions))
      << "</p>\n<table id=\"runs\">\n<tr><th class=\"l\">method</th><th class=\"l\">scene</th>"
         "<th>seed</th><th class=\"l\">version</th><th class=\"l\">log sha256</th>"
         "<th class=\"l\">source</th><th class=\"l\">configuration</th></tr>\n";
    for (const auto& r : runs) {
      const RunInfo& i = r.metrics.run;
      h << "<tr><td class=\"l\">" << html_escape(i.method) << "</td><td class=\"l\">"
        << html_escape(i.scene) << "</td><td>" << i.seed << "</td><td class=\"l\">"
        << html_escape(i.version) << "</td><td class=\"l\"><code>" << html_escape(i.log_sha256)
        << "</code></td><td class=\"l\"><code>" << html_escape(r.source)
        << (i.log.empty() ? "" : "<br>" + html_escape(i.log)) << "</code></td><td class=\"l\">"
        << "<details><summary>show</summary><pre>" << html_escape(i.config)
        << "</pre></details></td></tr>\n";
      for (const auto& w : r.metrics.log_warnings) {
        h << "<tr><td></td><td class=\"l warn\" colspan=\"6\">log read only in part: "
          << html_escape(w) << "</td></tr>\n";
      }
    }
    h << "</table>\n</body>\n</html>\n";
    out.html = h.str();
  }
  return out;
}

Result<std::vector<std::filesystem::path>> report_files(const std::filesystem::path& html_path) {
  std::string ext = html_path.extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  if (ext != ".html" && ext != ".htm") {
    return error(ErrorCode::kInvalidArgument,
                 html_path.string() + ": the report needs an .html file name");
  }
  std::filesystem::path csv = html_path, json = html_path;
  csv.replace_extension(".csv");
  json.replace_extension(".json");
  return std::vector<std::filesystem::path>{html_path, csv, json};
}

Status write_report(const ReportOutput& report, const std::filesystem::path& html_path) {
  auto write = [](const std::filesystem::path& p, const std::string& text) -> Status {
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    if (!out) return error(ErrorCode::kIo, p.string() + ": cannot write");
    out << text;
    out.close();
    if (!out) return error(ErrorCode::kIo, p.string() + ": write failed");
    return Status::ok();
  };
  auto files = report_files(html_path);
  if (!files) return files.status();
  if (Status s = write((*files)[0], report.html); !s) return s;
  if (Status s = write((*files)[1], report.csv); !s) return s;
  return write((*files)[2], report.json);
}

}  // namespace semexp::metrics
