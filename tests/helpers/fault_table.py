"""The fault table (docs/faults.md), rendered from what the fault tests measured.

Each test in tests/faults records its row (``fault_row`` fixture, conftest.py) into
``out/faults.json`` at the end of the session; rows proven by tests elsewhere are listed
in ``REFERENCED`` with the test that holds them. ``python -m tests.helpers.fault_table`` prints
the Markdown table; ``--check`` exits 1 when docs/faults.md differs from it.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
README = REPO / "docs" / "faults.md"
MEASURED = Path(os.environ.get("COLDPHASE_FAULTS_JSON", REPO / "out" / "faults.json"))
SECTION = "# Faults and bad input"
HEADER = "| fault | trials | data recovered | outcome | test |\n|---|---|---|---|---|"

# Rows measured by tests/faults, in table order: row id -> order key.
PRODUCERS = [
    "kill9",
    "disk_full_tmpfs",
    "unknown_flood",
    "xcp_power_cut",
    "xcp_garbage",
    "data_no_hot_phase",
    "data_hot_cut_short",
    "data_no_oil_tc",
    "data_open_tc",
    "data_no_xcp",
    "data_no_map_no_ecu_fuel",
    "bags_negative",
    "bags_hot_gt_2x_cold",
    "time_backwards",
    "time_backwards_mf4",
    "time_jitter",
    "damaged_report",
    # files other tools wrote (tests/faults/test_fault_foreign.py, tests/helpers/foreign.py)
    "foreign_canape_ftp75",
    "foreign_inca_ftp75",
    "foreign_asammdf410_bus_only",
    "foreign_asammdf411_two_buses",
    "foreign_asammdf410_own_timebases",
    "foreign_asammdf330_inca",
    "foreign_asammdf330_own_timebases",
    "foreign_python_can_logger",
    "foreign_mcap_json_signals",
    "foreign_mcap_protobuf_can",
    "foreign_mcap_ros2_can_msgs",
    "foreign_canalyzer_log",
    "foreign_canoe_log",
    "foreign_pcan_log",
    "foreign_candump",
    "foreign_batch",
]

# Faults proven by existing tests elsewhere (not repeated here): fault, trials, recovered, outcome, test.
REFERENCED = [
    ("SIGTERM / Ctrl-C while recording (MCAP, MF4)", "1 each", "all 192,000 frames, byte for byte",
     "exit 130, file complete",
     "tests/recorder/test_recorder_cli.py::test_a_simulated_us06_is_recorded_whole_into_mcap_and_mf4"),
    ("disk full (file size limit, EFBIG)", "1", "every frame flushed (> 10,000)",
     "exit 6, one line naming `daq recover`",
     "tests/recorder/test_recorder_errors.py::test_a_full_disk_stops_with_exit_6_and_keeps_what_was_flushed"),
    ("vcan0 link down / interface deleted and back (VM)", "1", "frames before and after the outage",
     "`can_bus_lost` / `can_bus_back` events, recording resumes",
     "tests/vm/guest/test_record_vcan.py::test_simulated_us06_fd_frames_and_outages_on_vcan0 (QEMU, `-m vm`)"),
    ("bus error frames (bus-off class 0x40), bad checksums, wrong DLC, counter jumps", "1",
     "every frame kept as received",
     "counted exactly in the quality record, `can_error_frames` event",
     "tests/recorder/test_recorder_cli.py::test_faults_are_counted_in_the_file_and_two_buses_kept_apart"),
    ("an ECU that locks DAQ and CAL/PAG behind seed & key: no --xcp-seed-key, a wrong key, a library that is not "
     "there", "3", "the ECU's pages unchanged",
     "one line naming the locked resources and --xcp-seed-key (exit 4; a missing library exit 3); with the key the "
     "recording and the write go through",
     "tests/xcp/test_xcp_seed_key.py"),
    ("XCP slave absent at CONNECT (UDP, TCP)", "2", "-", "one-line DeviceError, exit 4, no file",
     "tests/xcp/test_xcp_source.py::test_no_slave_is_one_clear_error"),
    ("XCP slave that never answers CONNECT (UDP, TCP)", "2", "-", "asked once (no retries), one-line DeviceError",
     "tests/xcp/test_xcp_source.py::test_a_slave_that_never_answers_is_asked_once"),
    ("XCP ECU reset mid-DAQ (announced / power cut; UDP, TCP, CAN)", "6", "every sample before and after",
     "one reconnect, awaited; gap marked; the reason names the announced reset or the silent cut",
     "tests/xcp/test_xcp_source.py::test_ecu_reset_mid_run_is_survived_and_the_gap_marked"),
    ("Vector's XCPlite slave SIGKILLed mid-recording and restarted on its port (UDP, TCP; a log and a terminal)",
     "3",
     "every sample before and after (the slave's own counters)",
     "ECU lost / back said on the terminal at once; gap marked; summary: 1 gap, 1 reconnect",
     "tests/xcp/test_xcplite_record.py::"
     "test_xcplite_killed_mid_recording_is_said_lost_and_back_and_every_sample_kept"),
    ("an A2L of the other byte order than the slave's CONNECT answer (MOD_COMMON MSB_FIRST, or words swapped, "
     "against XCPlite's and our slave's Intel); a slave that addresses its memory in words", "5", "-",
     "`daq record` and `daq calibrate` refuse at CONNECT in one line (exit 3; 4 for the word-addressed slave), no "
     "file; before, every value was read byte-swapped or from the wrong place",
     "tests/xcp/test_xcplite_a2l.py::test_an_a2l_of_the_other_byte_order_is_refused_at_connect, "
     "tests/xcp/test_xcp_connect_checks.py"),
    ("an ECU MF4 (INCA, CANape) whose raster marks samples invalid (MDF 4 invalidation bits), or holds a channel "
     "array that is not square; a bus-logging MF4 with invalid records", "5",
     "every valid sample and frame; each array element where its block puts it",
     "read, invalid samples absent and invalid records no frame (as python-can), with a note; before, the file was "
     "refused as damaged, and asammdf's element channels of a 6 x 8 map were read with its rows shifted",
     "tests/foreign_files/test_mdf_raster_channels.py, tests/io/test_runfile_bus_logging.py"),
    ("truncated MCAP (hypothesis)", "bounded fuzz", "the intact prefix",
     "complete=False with notes, never another exception",
     "tests/io/test_runfile_damage.py::test_truncated_mcap_gives_the_prefix_it_holds"),
    ("bit-flipped MCAP (hypothesis)", "bounded fuzz", "intact chunks",
     "BadInputError or partial, never another exception",
     "tests/io/test_runfile_damage.py::test_bit_flipped_mcap_never_raises_anything_else"),
    ("truncated / bit-flipped MF4 (hypothesis)", "30 examples", "CRC-checked columns", "BadInputError or partial",
     "tests/io/test_runfile_damage.py::test_damaged_mf4_gives_bad_input_or_data_never_another_exception"),
    ("foreign MCAP / MF4 / MDF 3 files and BLF / ASC / TRC / candump logs mutated: truncated, bit-flipped, "
     "block links pointed elsewhere, counts set huge "
     "(hypothesis, each read in a child process with a 10 s limit)",
     "12 per reader (10,000 in benchmarks/fuzz_readers.py)",
     "what the intact part holds", "a RunData or one line; never another exception, a crash or a hang",
     "tests/io/test_fuzz_readers.py::test_a_damaged_foreign_file_is_read_or_refused_in_one_line"),
    ("empty file, wrong file type, folder without a run file, unknown suffix", "per case", "-",
     "one-line BadInputError, exit 3",
     "tests/io/test_runfile_damage.py (test_empty_file, test_wrong_file_type, test_cli_reports_bad_input_in_one_line)"),
    ("a folder of split files that cover the same time twice (two loggers' files, a copy beside the original), "
     "lie more than 6 h apart (two tests), were recorded at other time scales or count from their own starts, "
     "two test sheets inside it, or a CANedge-compressed split among them", "per case", "-",
     "one line naming both files (or the pause, the scales, the sheets, the .MFC), exit 3; an overlap under 1 s "
     "sorted and noted",
     "tests/io/test_run_folder.py::test_the_command_line_reads_a_folder_and_refuses_one_in_one_line"),
    ("a run whose data span days (two tests' frames in one file, 300 days apart; a clock that jumped)", "1", "-",
     "exit 5, one line naming the span and the longest pause, at once (before: the 10 Hz grid of the whole span, "
     "minutes and gigabytes)",
     "tests/postproc/test_pp_run_folder.py::test_a_run_spanning_days_is_refused_in_one_line_not_gridded"),
    ("malformed DBC / TOML for `daq record`", "per case", "-", "one line, exit 3, no file",
     "tests/recorder/test_recorder_errors.py::test_bad_input_is_one_line_and_no_file"),
    ("missing, junk or malformed A2L", "per case", "-", "one-line BadInputError",
     "tests/xcp/test_xcp_a2l.py::test_bad_a2l_inputs"),
    ("A2L variable that cannot be measured "
     "(quadratic RAT_FUNC, bad FORM, pointer, FLOAT16, unknown member, index out of range)",
     "12 cases", "-", "one-line BadInputError naming the variable and why",
     "tests/xcp/test_a2l_corpus.py::test_what_cannot_be_measured_is_named_in_one_line"),
    ("public A2Ls nobody here wrote: a linked list of pointer members, an A2ML left open (pya2ldb loops), "
     "TAB_INTP defaults, bit-masked parameters, BIT_OPERATION, a foreign BYTE_ORDER, an unquoted /include, "
     "names after comments and with brackets in the cut-out",
     "46 files (docs/recording.md)", "-",
     "read as pya2ldb reads them, or one line with exit 3; never a traceback or a hang",
     "tests/xcp/test_a2l_real.py, "
     "tests/xcp/test_a2l_scan.py::test_names_after_comments_and_with_brackets_are_cut_out"),
    ("fuel counter wrapping at 65536 uL, restarting at key-on", "1", "every uL across the wrap and the restart",
     "exact unwrapped totals",
     "tests/postproc/test_pp_decode.py::test_fuel_counter_unwraps_through_wraps_and_restarts_at_key_on"),
    ("no bag results", "1", "-", "one line, exit 5",
     "tests/postproc/test_pp_cli.py::test_run_without_bags_is_a_data_error"),
    ("a CAN log (BLF) with no frame of the DBC: another car's, or the wrong DBC", "1", "-",
     "one line, exit 5: \"…none of its 50 CAN frames (… ids: 0x…) is a message of the project's dbc/vehicle.dbc: "
     "another vehicle's log? give its database with --dbc FILE\"",
     "tests/postproc/test_pp_canlogs.py::test_cli_a_log_with_no_frame_of_the_dbc_is_one_line_exit_5"),
    ("a CAN log and an ECU file with no signal in common to align their clocks on", "1", "-",
     "one line, exit 5: \"…no signal in common…\"",
     "tests/postproc/test_pp_canlogs.py::test_cli_an_ecu_file_with_no_signal_in_common_is_one_line_exit_5"),
    ("an ECU file of another run: its engine speed matches the log's nowhere", "1", "-",
     "DataError (exit 5): \"…not of the same run\"",
     "tests/postproc/test_pp_canlogs.py::test_the_clock_fit_recovers_a_known_offset_and_drift_from_a_synthetic_trace"),
    ("junk or cut in half: BLF, ASC, TRC, candump log", "4 formats x 2", "the frames before the cut",
     "one-line BadInputError (exit 3), or the frames before the cut (a cut BLF marked incomplete)",
     "tests/postproc/test_pp_canlogs.py::test_a_damaged_log_is_one_line_or_keeps_what_precedes_the_damage"),
    ("a BLF cut inside a log container (file size as its header declares, an object missing)", "3 files",
     "the objects before the cut", "complete=False, a note: \"…1 of the 2 objects its header counts, 1 lost…\"",
     "tests/io/test_foreign_logs.py::test_a_blf_cut_inside_a_container_is_incomplete_by_its_object_count"),
    ("error frames python-can drops: BLF CAN_ERROR and CAN_FD_ERROR_64 objects, TRC Error / ER lines, candump "
     "ERROR lines (python-can stops at TRC 1.0's and candump's)", "4 BLF, 3 TRC, 1 candump",
     "every error frame, and the frames after it", "error frames on the log's clock, counted by the decoder, a note",
     "tests/io/test_foreign_logs.py::test_trc_error_lines_are_error_frames_on_the_traces_clock"),
    ("a valid BLF of only LIN, Ethernet, driver-error or marker objects",
     "4", "-", "one line, exit 3: \"…a BLF with 1 object, none a CAN frame: 1 LIN\"",
     "tests/io/test_foreign_logs.py::test_a_valid_blf_without_can_frames_says_what_it_holds"),
    ("a candump frame of 10 bytes (classic) or 11 bytes (FD); candump's screen output; TRC 1.2", "4",
     "the frame's first 8 bytes; zero-filled to 12", "a note each (\"…10 bytes in the log, 8 kept\"); "
     "screen output and TRC 1.2 one line, exit 3, naming them",
     "tests/io/test_foreign_logs.py::test_a_long_candump_payload_is_noted_and_an_error_line_loses_nothing"),
    ("every shared BLF, ASC, TRC and candump file (../shared/data/foreign)", "80 files",
     "every frame python-can reads", "equal frame by frame (id, flags, channel, payload, time to 1 us), or one line "
     "naming the reason", "tests/io/test_foreign_logs.py::"
     "test_every_shared_can_log_reads_as_python_can_reads_it_or_is_refused_in_one_line"),
    ("a car's DBC with multiplexed, Motorola 9-byte, 63/64-bit or past-the-end signals (`--dbc`)", "7 messages",
     "every frame", "each signal equal to cantools frame by frame, a multiplexed one only in its page's frames "
     "(empty in CSV, null in Parquet, left out in Foxglove); a signal past its message: one note naming it, "
     "the others decoded",
     "tests/dbc/test_dbc_decode.py::test_csv_and_parquet_exports_hold_cantools_values_and_nothing_where_a_page_has_none"),
    ("another car's run and no `--engine`", "1", "-", "DataError (exit 5): \"…not a run of `daq simulate`…\"",
     "tests/postproc/test_pp_canlogs.py::test_another_cars_run_without_engine_file_stops_instead_of_borrowing_the_simulated_engine"),
    ("`daq calibrate` value outside the A2L's limits, or a name the A2L lacks", "per case", "the ECU's page unchanged",
     "one line, exit 3, nothing written (the valid values of the same call neither)",
     "tests/xcp/test_xcp_calibrate_cli.py::test_set_refuse_save_and_load"),
    ("calibration write to the reference page, or a page copy onto it (UDP, TCP, CAN)", "3", "the pages unchanged",
     "a write: refused before sending, the A2L's read-only page named in one line, exit 3; a copy onto it: "
     "the ECU's ERR_WRITE_PROTECTED named in one line, exit 4",
     "tests/xcp/test_xcp_calibration.py::test_write_read_back_limits_and_pages"),
    ("malformed DCM parameter file", "per case", "-",
     "one line naming file and line, exit 3",
     "tests/calibration/test_dcm.py::test_malformed_is_one_line"),
    ("malformed, damaged or hostile CDFX parameter file (not XML, cut short, root not MSRSW, no instance tree, an XML "
     "entity declared or used undeclared, a decimal comma, sizes that disagree with SW-ARRAYSIZE or the axes)",
     "per case", "-", "one line naming file and line, exit 3, nothing of the file used",
     "tests/calibration/test_cdfx.py::test_malformed_is_one_line_with_its_line"),
    ("`daq export` bad options: unknown format, suffix of another format, malformed `--raster`, `--raster` on "
     "foxglove, `--start` after `--end`", "per case", "the run unchanged, byte for byte",
     "one line, exit 2, no output or partial file",
     "tests/export/test_export_errors.py::test_bad_options_are_one_line_with_their_exit_code_and_leave_no_file"),
    ("`daq export` of a signal the run does not hold, or of a window past its end", "per case",
     "the run unchanged", "one line naming the signal or window, exit 5, no file",
     "tests/export/test_export_errors.py::test_bad_options_are_one_line_with_their_exit_code_and_leave_no_file"),
    ("an existing output without `--force`: `postproc report`/`compare` DIR, `residual --json/--csv`, "
     "`fit-friction`/`fit-motoring --json`, `daq recover --out`, `daq calibrate --save`", "3",
     "the existing file unchanged, nothing read", "one line, exit 3",
     "tests/io/test_output_options.py::test_an_existing_output_is_refused_without_force"),
    ("`daq export` onto the run itself (even with `--force`), or onto an existing file without `--force`", "2",
     "the run and the existing file unchanged", "one line, exit 2",
     "tests/export/test_export_errors.py::test_the_run_itself_or_an_existing_file_is_never_overwritten"),
    ("malformed cycle CSV, unknown cycle, unknown, non-numeric or out-of-limits calibration", "per case", "-",
     "one line, exit 3",
     "tests/postproc/test_pp_cycles.py::test_bad_cycle_files_and_options_are_one_line_and_exit_3"),
    ("`postproc compare` given a single run", "1", "-", "one line, exit 3",
     "tests/postproc/test_pp_compare.py::test_the_command_writes_its_page_and_verdicts"),
    ("engine file giving a curve by half (`[spark]` `retard_deg` without `eta_loss`)", "1", "-", "one line, exit 3",
     "tests/postproc/test_pp_engine_defaults.py::test_a_half_given_curve_is_one_line"),
    ("command-line numbers that are NaN, infinite, negative or past int64 ns (`--duration`, `--time-scale`, "
     "`--speedup`, `--start-delay`, `--soak`, `--seed`, `--bitrate`, `--ua`, `--end`, `--limit`), an option of "
     "the other mode (`daq simulate --out` with `--interface`/`--xcp`/`--truth`), a python-can config that is "
     "not INI or lacks its `--context`, an XCP host no resolver knows, a DBC that is a folder",
     "32 (from a sweep of 802 cases over every command)", "-",
     "one line and its exit code, nothing written or published; before: tracebacks, hangs over 60 s "
     "(`--duration nan`, `--start-delay inf`) or taken unsaid",
     "tests/recorder/test_recorder_errors.py::test_bad_input_is_one_line_and_no_file, "
     "tests/sim/test_sim_options.py, tests/xcp/test_xcp_options.py, tests/export/test_export_errors.py, "
     "tests/postproc/test_pp_cli.py, "
     "tests/calibration/test_image_offline.py::test_refusals_are_one_line_and_write_nothing"),
    ("an output onto the command's own run (`fit-friction RUN --json RUN --force`), two outputs onto one file, "
     "`daq simulate`'s NAME.test.toml / .truth.json (or `--truth`, `--test-sheet`) and lab_engine's `--out` "
     "existing", "7", "the run, the test sheet and the engine file unchanged",
     "one line, exit 3, even with `--force` for the run itself; before: the recording or the lab's bags replaced",
     "tests/io/test_output_options.py, tests/sim/test_sim_options.py::"
     "test_a_test_sheet_or_truth_beside_the_run_is_kept_without_force"),
    ("a test sheet's bag infinite or over 100 kg, its [fuel] LHV or density outside the engine file's limits",
     "4", "-", "one line, exit 5; before: an OverflowError's traceback, or the value dropped unsaid",
     "tests/postproc/test_pp_cli.py::test_a_test_sheet_bag_or_fuel_out_of_bounds_is_one_line"),
]


def load_measured(path: Path = MEASURED) -> dict[str, dict]:
    return json.loads(path.read_text()) if path.exists() else {}


def render(measured: dict[str, dict]) -> str:
    lines = [HEADER]
    for key in PRODUCERS:
        if key in measured:
            r = measured[key]
            lines.append(f"| {r['fault']} | {r['trials']} | {r['recovered']} | {r['outcome']} | `{r['test']}` |")
    for fault, trials, recovered, outcome, test in REFERENCED:
        lines.append(f"| {fault} | {trials} | {recovered} | {outcome} | {test} (existing) |")
    return "\n".join(lines)


def readme_table(text: str | None = None) -> str:
    text = README.read_text() if text is None else text
    if SECTION not in text:
        return ""
    rest = text.split(SECTION, 1)[1]
    rows = [line for line in rest.splitlines() if line.startswith("|")]
    return "\n".join(rows)


def main(argv: list[str]) -> int:
    measured = load_measured()
    table = render(measured)
    if "--check" in argv:
        missing = [k for k in PRODUCERS if k not in measured]
        if missing:
            print(f"not measured (run python -m pytest tests/faults): {', '.join(missing)}", file=sys.stderr)
            return 1
        if readme_table() != table:
            print("docs/faults.md differs from what the tests measured", file=sys.stderr)
            return 1
        return 0
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
