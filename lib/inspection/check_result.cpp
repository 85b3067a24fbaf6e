#include "ldvcal/inspection/check_result.h"

#include <algorithm>

namespace ldvcal {

const char* CheckStatusName(CheckStatus status) {
  switch (status) {
    case CheckStatus::kOk: return "ok";
    case CheckStatus::kWarning: return "warning";
    case CheckStatus::kError: return "error";
  }
  return "?";
}

CheckStatus InspectionReport::Worst() const {
  CheckStatus worst = CheckStatus::kOk;
  for (const CheckResult& c : checks) worst = std::max(worst, c.status);
  return worst;
}

std::vector<const CheckResult*> InspectionReport::WithStatus(CheckStatus status) const {
  std::vector<const CheckResult*> found;
  for (const CheckResult& c : checks) {
    if (c.status == status) found.push_back(&c);
  }
  return found;
}

const CheckResult* InspectionReport::Find(const std::string& name) const {
  for (const CheckResult& c : checks) {
    if (c.name == name) return &c;
  }
  return nullptr;
}

}  // namespace ldvcal
