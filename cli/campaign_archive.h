// Storage of a calibration campaign.
//
// Every finished simulation is first written atomically as its own HDF5 file in the run
// journal, `<archive>.runs/<key>-<hash>.h5` (the hash covers every resolved input and the
// program version, so a changed configuration never reuses a stale run). The campaign
// archive `<archive>` is then rebuilt under a temporary name and renamed: it holds a copy of
// every finished run under /runs/<key>, and each moisture content's design, fitted models,
// search and verification decisions as JSON documents. A kill or power loss at any moment
// leaves the previous archive and every finished run intact; a half-written run is only a
// temporary file, discarded on the next start.
#pragma once

#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pelletcal/calibration/campaign.h"
#include "pelletcal/core/simulate.h"
#include "sim_config.h"

namespace pelletcal::cli {

using calibration::RunRecord;  // what the campaign needs back from one simulation

// HDF5 (serial build) is not thread-safe: every call in the campaign holds this lock.
std::mutex& HdfMutex();

// 64-bit FNV-1a of the text, as 16 hex digits.
std::string HashText(const std::string& text);

std::string JournalDirFor(const std::string& archive_path);

// The record of a finished simulation stored (or, with file "(memory)", kept) under `file`.
RunRecord RecordFromResult(const std::string& key, const std::string& file, const core::SimulationResult& result);
// Writes the run file atomically and returns the record; on a failed write throws.
RunRecord StoreRun(const std::string& path, const std::string& key, const SimulateInputs& inputs,
                   const core::SimulationResult& result);
// Reads a finished run file; false if it is unreadable (then it is treated as missing).
bool LoadRun(const std::string& path, const std::string& key, const core::QuasiStaticCriteria& criteria,
             RunRecord* record);

struct ArchiveContents {
  std::string campaign_toml, measurements_csv, command_line;
  std::vector<RunRecord> runs;   // finished runs, copied from their journal files
  nlohmann::json decisions;      // per moisture: designs, models, searches, verification
};
// What an existing file is, judged by the markers this program writes: a campaign archive
// holds the root attributes program_version, campaign_toml and decisions_json and a group
// /runs; a run file (`simulate -o`, the journal) the root attributes program_version and
// config_toml and a group /summary. Any other HDF5 file (h5py, h5mkgrp, another program's) is
// kForeignHdf5, and so is an HDF5 file without the program's stamp (cli/hdf5_stamp.h: only
// stamped files are opened); a stamped file whose checksum or length no longer matches is
// kCorruptStamped; anything else (text, an unstamped file that is not HDF5) is kNotHdf5.
enum class Hdf5FileRole { kNotHdf5, kForeignHdf5, kCorruptStamped, kRunFile, kCampaignArchive };
Hdf5FileRole ClassifyHdf5File(const std::string& path);

// Rebuilds `path` atomically from `contents`. Runs of an existing archive at `path` whose keys
// `contents` does not hold (earlier invocations, other moisture contents) are carried over
// when `path` is a campaign archive (a foreign file replaced with --force contributes nothing).
void WriteArchive(const std::string& path, const ArchiveContents& contents);
// The decisions document of an existing archive (an empty object if there is none or `path`
// is not a campaign archive).
nlohmann::json ReadArchiveDecisions(const std::string& path);

}  // namespace pelletcal::cli
