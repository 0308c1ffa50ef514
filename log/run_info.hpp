#pragma once
// The "semexp.run" metadata record: the fields of semexp.RunInfo (log/schemas/semexp/
// run_info.proto) as text, one key per field, named as the field.

#include <map>
#include <string>

#include "common/result.hpp"
#include "log/log_writer.hpp"
#include "semexp/run_info.pb.h"

namespace semexp::log {

semexp::RunInfo to_run_info(const RunHeader& header);
std::map<std::string, std::string> run_metadata(const RunHeader& header);
std::map<std::string, std::string> run_metadata(const semexp::RunInfo& info);

// Keys that are not RunInfo fields are ignored (a newer minor version may add some); a value
// that does not parse as its field's type fails with kBadInput naming the key.
Result<semexp::RunInfo> parse_run_metadata(const std::map<std::string, std::string>& metadata);

}  // namespace semexp::log
