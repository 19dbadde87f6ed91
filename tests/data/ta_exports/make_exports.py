#!/usr/bin/env python3
"""Writes the texture-analyser style exports of this folder from ../tpa/reference_curve_mm.csv.

Every file holds the same curve (in one test of the multi-test files), in the dialects that
instruments and spreadsheets write; `pelletcal tpa` must give every file the metrics of the
plain CSV (tests/cli/ta_exports_test.cpp). Run once; the outputs are committed.
"""
import pathlib

HERE = pathlib.Path(__file__).resolve().parent
GRAM_FORCE_N = 9.80665e-3


def reference_rows():
    rows = []
    for line in (HERE.parent / "tpa" / "reference_curve_mm.csv").read_text().splitlines():
        if not line or line.startswith("#") or line.startswith("time"):
            continue
        rows.append(tuple(float(v) for v in line.split(",")))
    return rows  # (time s, displacement mm, force N)


def num(v, decimal_comma=False):
    text = repr(float(v))
    return text.replace(".", ",") if decimal_comma else text


def write(name, text, bom=False, newline="\n"):
    data = text.replace("\n", newline).encode("utf-8")
    (HERE / name).write_bytes((b"\xef\xbb\xbf" if bom else b"") + data)


rows = reference_rows()

# Excel "CSV UTF-8": byte-order mark, CRLF, force in grams, columns in the instrument's order.
write("excel_utf8_bom.csv",
      "Force (g),Distance (mm),Time (s)\n" +
      "".join(f"{num(f / GRAM_FORCE_N)},{num(z)},{num(t)}\n" for t, z, f in rows), bom=True, newline="\r\n")

# Tab-separated export with title lines (test name, date, settings) above the header.
write("tab_title_lines.txt",
      "Texture Profile Analysis\nTest ID:\tpellet_10pct_03\nDate:\t2026-03-12\tTime:\t10:41:07\n"
      "Test speed:\t2.0\tmm/sec\nTrigger force:\t5.0\tg\n\n"
      "Force (g)\tDistance (mm)\tTime (sec)\n" +
      "".join(f"{num(f / GRAM_FORCE_N)}\t{num(z)}\t{num(t)}\n" for t, z, f in rows))

# Header and units on separate rows, force in kg(-force), time in ms.
write("tab_units_row.txt",
      "Time\tDistance\tForce\nms\tmm\tkg\n" +
      "".join(f"{num(t * 1e3)}\t{num(z)}\t{num(f / 9.80665)}\n" for t, z, f in rows))

# Semicolons with decimal commas (European spreadsheet locale), a title line, N and mm.
write("semicolon_decimal_comma.csv",
      "TPA export;pellet 10 %;\n"
      "Time (s);Distance (mm);Force (N)\n" +
      "".join(f"{num(t, True)};{num(z, True)};{num(f, True)}\n" for t, z, f in rows))

# Tab with decimal commas, units row in brackets, force in mN, distance in m.
write("tab_decimal_comma_units.txt",
      "Time\tDisplacement\tForce\n[s]\t[m]\t[mN]\n" +
      "".join(f"{num(t, True)}\t{num(z * 1e-3, True)}\t{num(f * 1e3, True)}\n" for t, z, f in rows))

# Three tests stacked, each with a title and its own header; test 2 is the reference curve.
def stacked_test(title, scale):
    return (f"{title}\n" "Force (g)\tDistance (mm)\tTime (sec)\n" +
            "".join(f"{num(scale * f / GRAM_FORCE_N)}\t{num(z)}\t{num(t)}\n" for t, z, f in rows) + "\n")
write("multi_test_stacked.txt",
      stacked_test("Test 1: pellet A", 0.9) + stacked_test("Test 2: pellet B", 1.0) +
      stacked_test("Test 3: pellet C", 1.1))

# Two tests side by side (the header repeats the columns); the first is shorter, so its
# cells are blank at the end. Test 2 is the reference curve.
short = rows[::2]
lines = ["pellet A,,,,pellet B,,", "Time (s),Distance (mm),Force (N),,Time (s),Distance (mm),Force (N)"]
for k, (t, z, f) in enumerate(rows):
    left = (f"{num(short[k][0])},{num(short[k][1])},{num(1.2 * short[k][2])}" if k < len(short) else ",,")
    lines.append(f"{left},,{num(t)},{num(z)},{num(f)}")
write("multi_test_side_by_side.csv", "\n".join(lines) + "\n")
