#include "wcs/formats/results.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "wcs/formats/output.h"

namespace wcs::formats {

std::string EvaluationCsv(const rl::Evaluation& ev) {
  std::ostringstream os;
  os << "episode,policy,cost,discounted_cost,diverged\n";
  for (int e = 0; e < ev.options.episodes; ++e)
    for (const auto& pe : ev.policies)
      os << ev.options.first_episode + e << "," << pe.name << "," << FormatDouble(pe.result.cost[e]) << ","
         << FormatDouble(pe.result.discounted_cost[e]) << "," << static_cast<int>(pe.result.diverged[e]) << "\n";
  return os.str();
}

std::string EvaluationJson(const rl::Evaluation& ev, const std::string& ratio_to) {
  const rl::PolicyEvaluation* ref = ev.Find(ratio_to);
  std::ostringstream os;
  os << "{\"episodes\": " << ev.options.episodes << ", \"horizon\": " << ev.options.horizon
     << ", \"seed\": " << ev.options.seed << ", \"compared\": " << JsonString(ev.policies.front().name)
     << ", \"ratio_to\": " << JsonString(ratio_to) << ", \"policies\": [";
  for (std::size_t j = 0; j < ev.policies.size(); ++j) {
    const auto& s = ev.policies[j].summary;
    os << (j ? ", " : "") << "{\"policy\": " << JsonString(ev.policies[j].name) << ", \"mean\": " << JsonNumber(s.mean)
       << ", \"std_error\": " << JsonNumber(s.std_error) << ", \"median\": " << JsonNumber(s.median)
       << ", \"std_dev\": " << JsonNumber(s.std_dev) << ", \"diverged\": " << s.diverged << ", \"finite_episodes\": " << s.episodes - s.diverged;
    if (ref) os << ", \"ratio\": " << JsonNumber(s.mean / ref->summary.mean);
    os << ", \"win_rate_of_" << ev.policies.front().name << "\": " << JsonNumber(ev.wins[j]) << "}";
  }
  os << "]}";
  return os.str();
}

std::string EvaluationTable(const rl::Evaluation& ev, const std::string& ratio_to) {
  const rl::PolicyEvaluation* ref = ev.Find(ratio_to);
  std::ostringstream os;
  char line[256];
  std::snprintf(line, sizeof line, "%-16s %13s %11s %13s %10s %12s %9s\n", "policy", "mean cost", "std error", "median",
                ("/" + ratio_to).substr(0, 10).c_str(), ("wins of " + ev.policies.front().name).substr(0, 12).c_str(),
                "diverged");
  os << line;
  for (std::size_t j = 0; j < ev.policies.size(); ++j) {
    const auto& s = ev.policies[j].summary;
    std::snprintf(line, sizeof line, "%-16s %13.2f %11.2f %13.2f %10.3f %12.3f %9d\n", ev.policies[j].name.c_str(), s.mean,
                  s.std_error, s.median, ref ? s.mean / ref->summary.mean : NAN, ev.wins[j], s.diverged);
    os << line;
  }
  return os.str();
}

}  // namespace wcs::formats
