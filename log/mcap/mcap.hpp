#pragma once
// semexp::mcap: the MCAP container, written from the public MCAP specification. Include this
// one header for the whole API: records (records.hpp), Writer (writer.hpp), RecordReader and
// Reader (reader.hpp), check_file and recover (check.hpp).

#include "log/mcap/check.hpp"
#include "log/mcap/reader.hpp"
#include "log/mcap/records.hpp"
#include "log/mcap/writer.hpp"
