#!/usr/bin/env python3
"""Write the sample programs in samples/ and their expected drill points.

Each sample is built as a list of source lines together with the list of holes the
generator itself intends to drill.  The expected-hole CSV is written from that list, so
it is independent of any interpreter: if holecomp (or rs274) disagrees, one of them has
a bug worth looking at.

Expected-hole CSV: header ``index,line,cycle,x,y,z,r``; ``line`` is the 1-based source
line of the block that drills, ``z`` the absolute bottom of the hole, ``r`` the absolute
Z where the drilling feed starts.  Values are in the program's own units.

Usage: python3 tools/gen_samples.py [REPO_ROOT]   (standard library only)
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path


@dataclass
class Hole:
    line: int
    cycle: str
    x: float
    y: float
    z: float
    r: float


@dataclass
class Program:
    """Source lines being written plus the holes they drill."""

    lines: list[str] = field(default_factory=list)
    holes: list[Hole] = field(default_factory=list)

    def add(self, text: str) -> int:
        """Append one source line and return its 1-based line number."""
        self.lines.append(text)
        return len(self.lines)

    def drill(self, text: str, cycle: str, x: float, y: float, z: float, r: float) -> None:
        """Append a line that drills one hole."""
        line = self.add(text)
        self.holes.append(Hole(line, cycle, x, y, z, r))

    def text(self, eol: str) -> str:
        return "".join(line + eol for line in self.lines)


def num(v: float) -> str:
    """A value for the CSV: shortest round-trip decimal, no float noise."""
    v = round(v, 6)
    if v == 0:
        v = 0.0  # no "-0.0"
    s = repr(v)
    return s


def fanuc_mm(v: float) -> str:
    """Fanuc metric style: always a decimal point, integers as ``100.``."""
    v = round(v, 3)
    if v == int(v):
        return f"{int(v)}."
    return f"{v:.3f}".rstrip("0")


def inch4(v: float) -> str:
    return f"{v:.4f}"


def plain(v: float) -> str:
    """LinuxCNC / Sinumerik style: integers without a point, no trailing zeros."""
    v = round(v, 4)
    if v == int(v):
        return str(int(v))
    return f"{v:.4f}".rstrip("0")


def write_csv(path: Path, holes: list[Hole]) -> None:
    out = ["index,line,cycle,x,y,z,r"]
    for i, h in enumerate(holes):
        out.append(f"{i},{h.line},{h.cycle},{num(h.x)},{num(h.y)},{num(h.z)},{num(h.r)}")
    path.write_text("\n".join(out) + "\n", encoding="ascii", newline="\n")


def write_sample(root: Path, name: str, ext: str, prog: Program, eol: str = "\n",
                 sidecar_units: str | None = None) -> None:
    folder = root / "samples" / name
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{name}.{ext}").write_bytes(prog.text(eol).encode("ascii"))
    write_csv(folder / f"{name}.holes.expected.csv", prog.holes)
    if sidecar_units is not None:
        (folder / f"{name}.holecomp.toml").write_text(
            f"# Sidecar stub for {name}.{ext}: no correction model is configured,\n"
            "# so `holecomp correct` leaves the program byte-identical.\n"
            f'units = "{sidecar_units}"\n',
            encoding="ascii", newline="\n")


# --------------------------------------------------------------------------------------
# launch-container: Fanuc, CRLF, G81 with modal continuation, 4 rows x 69 holes.

def launch_container() -> Program:
    p = Program()
    p.add("%")
    p.add("O1001 (LAUNCH CONTAINER FACE LC-4410 - DRILL 276 HOLES)")
    p.add("(PART NUMBER LC-4410-200 REV C)")
    p.add("(MATERIAL AL 7075-T7351, SURFACE Z0.)")
    p.add("(TOOL T1 - DRILL D6.0 CARBIDE 140 DEG)")
    p.add("(ROWS Y150. Y350. Y550. Y750. - X100. TO X6900. PITCH 100.)")
    p.add("N10 G21 G17 G40 G49 G80 G90")
    p.add("N20 T1 M06")
    p.add("N30 G54")
    p.add("N40 S3000 M03")
    p.add("N50 G00 X100. Y150.")
    p.add("N60 G43 H01 Z50. M08")
    z, r = -6.0, 2.0
    xs = [100.0 * i for i in range(1, 70)]
    first = True
    for row, y in enumerate([150.0, 350.0, 550.0, 750.0]):
        order = xs if row % 2 == 0 else list(reversed(xs))
        for j, x in enumerate(order):
            if first:
                text = f"G99 G81 X{fanuc_mm(x)} Y{fanuc_mm(y)} Z{fanuc_mm(z)} R{fanuc_mm(r)} F200."
                first = False
            elif j == 0:
                text = f"X{fanuc_mm(x)} Y{fanuc_mm(y)}"
            else:
                text = f"X{fanuc_mm(x)}"
            p.drill(text, "G81", x, y, z, r)
    p.add("G80")
    p.add("G00 Z50. M09")
    p.add("M05")
    p.add("M30")
    p.add("%")
    return p


# --------------------------------------------------------------------------------------
# fuselage-joint: LinuxCNC, G83 peck, three staggered double rows (81 holes).

def spaced(word: str) -> str:
    """Put LinuxCNC-legal spaces inside a word: ``X130`` -> ``X 1 30``."""
    letter, digits = word[0], word[1:]
    if len(digits) >= 2:
        return f"{letter} {digits[0]} {digits[1:]}"
    return f"{letter} {digits}"


def fuselage_joint() -> Program:
    p = Program()
    p.add("(FUSELAGE LAP JOINT FJ-0731 - STRINGER 14 TO 16)")
    p.add("(THREE STAGGERED DOUBLE ROWS, PITCH 20, ROW SPACING 20)")
    p.add("(TOOL 2: DRILL 4.1 MM, PECK 2.5 MM)")
    p.add("G21 G17 G90 G40 G49 G80 G94")
    p.add("T2 M6")
    p.add("S4500 M3")
    p.add("G0 Z25")
    strips = [
        # (y of the outer row, y of the inner row, bottom z, r plane)
        (10.0, 30.0, -8.0, 1.0),
        (100.0, 120.0, -10.0, 1.5),
        (190.0, 210.0, -8.0, 1.0),
    ]
    q = 2.5
    spaced_budget = 6  # how many blocks get spaces inside words
    n = 0
    for s, (y1, y2, z, r) in enumerate(strips):
        row1 = [10.0 + 20.0 * i for i in range(14)]          # 10..270
        row2 = list(reversed([20.0 + 20.0 * i for i in range(13)]))  # 260..20
        p.add(f"(STRIP {s + 1}: Y{plain(y1)} AND Y{plain(y2)})")
        p.add(f"G0 X{plain(row1[0])} Y{plain(y1)}")
        for k, x in enumerate(row1):
            if k == 0:
                text = (f"G98 G83 X{plain(x)} Y{plain(y1)} Z{plain(z)} R{plain(r)} "
                        f"Q{plain(q)} F120")
            else:
                text = f"X{plain(x)}"
                n += 1
                if n % 9 == 4 and spaced_budget > 0:
                    text = spaced(text)
                    spaced_budget -= 1
            p.drill(text, "G83", x, y1, z, r)
        for k, x in enumerate(row2):
            if k == 0:
                text = f"X{plain(x)} Y{plain(y2)}"
                if s == 1:
                    text = f"{spaced('X' + plain(x))} {spaced('Y' + plain(y2))}"
            else:
                text = f"X{plain(x)}"
                n += 1
                if n % 9 == 4 and spaced_budget > 0:
                    text = spaced(text)
                    spaced_budget -= 1
            p.drill(text, "G83", x, y2, z, r)
        p.add("G80")
        p.add("G0 Z25")
    p.add("M5")
    p.add("M2")
    return p


# --------------------------------------------------------------------------------------
# sinumerik-panel: MCALL CYCLE81 / CYCLE82 / CYCLE83 with position blocks.

def sinumerik_panel() -> Program:
    p = Program()
    p.add("%_N_SINUMERIK_PANEL_MPF")
    p.add(";$PATH=/_N_MPF_DIR")
    p.add("; ACCESS PANEL SP-220 - DRILL FASTENER HOLES")
    p.add("; TOOL T3 DRILL D4.1, SURFACE Z0 (STEP AT Z-1.5 FOR THE DOUBLER)")
    n = 10

    def nb(text: str) -> str:
        nonlocal n
        s = f"N{n} {text}"
        n += 10
        return s

    p.add(nb("G17 G90 G71 G94"))
    p.add(nb("T3 D1"))
    p.add(nb("M6"))
    p.add(nb("S4000 M3"))
    p.add(nb("G0 X0 Y0 Z50"))
    # First call: RTP 50, RFP 0, SDIS 2, DP -5 -> r = 2, z = -5.
    p.add(nb("MCALL CYCLE81(50, 0, 2, -5, )") + " ; FRAME HOLES DEPTH 5")
    for y in (20.0, 180.0):
        xs = [20.0 + 40.0 * i for i in range(8)]  # 20..300
        if y == 180.0:
            xs.reverse()
        for k, x in enumerate(xs):
            text = f"X{plain(x)} Y{plain(y)}" if k == 0 else f"X{plain(x)}"
            p.drill(nb(text), "CYCLE81", x, y, -5.0, 2.0)
    p.add(nb("MCALL"))
    p.add(nb("G0 Z50"))
    # Second call: doubler, RFP -1.5, SDIS 2, no DP, DPR 8 -> r = 0.5, z = -9.5.
    p.add(nb("MCALL CYCLE82(50, -1.5, 2, , 8, 0.5)") + " ; DOUBLER HOLES, DWELL 0.5 S")
    for y in (60.0, 100.0, 140.0):
        for x in (60.0, 260.0):
            p.drill(nb(f"X{plain(x)} Y{plain(y)}"), "CYCLE82", x, y, -9.5, 0.5)
    p.add(nb("MCALL"))
    # Third call: deep peck, RFP 0, SDIS 1, DP -12, FDEP -3 ... -> r = 1, z = -12.
    p.add(nb("MCALL CYCLE83(50, 0, 1, -12, , -3, , 2, 0, 0, 1, 0)"))
    for x in (140.0, 180.0):
        p.drill(nb(f"X{plain(x)} Y100"), "CYCLE83", x, 100.0, -12.0, 1.0)
    p.add(nb("MCALL"))
    p.add(nb("G0 Z100"))
    p.add(nb("M30"))
    return p


# --------------------------------------------------------------------------------------
# explicit-drill: Fanuc without cycles.

def explicit_drill() -> Program:
    p = Program()
    p.add("%")
    p.add("O2002 (BRACKET BK-17 - EXPLICIT DRILLING, NO CYCLES)")
    p.add("(TOOL T4 - DRILL D5.0)")
    p.add("G21 G17 G40 G49 G80 G90")
    p.add("T4 M06")
    p.add("S2500 M03")
    p.add("G43 H04 G00 Z50.")
    for y in (15.0, 45.0, 75.0):
        for x in (20.0, 52.5, 85.0, 117.5):
            p.add(f"G00 X{fanuc_mm(x)} Y{fanuc_mm(y)}")
            p.add("G00 Z2.")
            p.drill("G01 Z-5. F200.", "explicit", x, y, -5.0, 2.0)
            p.add("G00 Z5.")
    p.add("G00 Z50.")
    p.add("M05")
    p.add("M30")
    p.add("%")
    return p


# --------------------------------------------------------------------------------------
# incremental-repeat: LinuxCNC G91 cycles with L repeats.

def incremental_repeat() -> Program:
    """G91 G81 with L: R is relative to the Z at the start of the cycle series and Z is
    relative to the R plane; every repeat adds the X/Y increment.  G98 is stated so each
    series starts from the same initial Z (with G99 it would start from the R plane)."""
    p = Program()
    p.add("(RAIL RL-88 - INCREMENTAL ROWS WITH L REPEATS)")
    p.add("(TOOL 5: DRILL 6.6 MM)")
    p.add("G21 G17 G90 G40 G49 G80 G94")
    p.add("T5 M6")
    p.add("S3200 M3")
    p.add("G0 Z10")
    z0 = 10.0
    rows = [
        # (start x, start y, dx, dy, R word, Z word, L)
        (0.0, 20.0, 25.0, 0.0, -8.0, -7.0, 8),
        (0.0, 45.0, 25.0, 0.0, -8.0, -7.0, 8),
        (12.5, 70.0, 25.0, 0.0, -9.0, -4.5, 7),
        (210.0, 95.0, 0.0, 15.0, -7.5, -12.5, 5),
    ]
    for x0, y0, dx, dy, rw, zw, l in rows:
        p.add(f"G90 G0 X{plain(x0)} Y{plain(y0)}")
        line = p.add(f"G98 G91 G81 X{plain(dx)} Y{plain(dy)} R{plain(rw)} Z{plain(zw)} L{l} F150")
        r = z0 + rw
        z = r + zw
        for i in range(1, l + 1):
            p.holes.append(Hole(line, "G81", x0 + i * dx, y0 + i * dy, z, r))
        p.add("G90 G80")
    p.add("G0 Z50")
    p.add("M5")
    p.add("M2")
    return p


# --------------------------------------------------------------------------------------
# inch-plate: Fanuc G20, G83 peck, 4-decimal inch values.

def inch_plate() -> Program:
    p = Program()
    p.add("%")
    p.add("O3003 (ANGLE PLATE AP-5 - INCH)")
    p.add("(TOOL T6 - DRILL 0.2500 DIA, PECK 0.1500)")
    p.add("G20 G17 G40 G49 G80 G90")
    p.add("T6 M06")
    p.add("S3500 M03")
    p.add("G00 X1.2500 Y0.7500")
    p.add("G43 H06 Z1.0000")
    z, r = -0.625, 0.1
    first = True
    for row, y in enumerate((0.75, 2.0, 3.25)):
        xs = [1.25 * i for i in range(1, 6)]
        if row % 2 == 1:
            xs.reverse()
        for k, x in enumerate(xs):
            if first:
                text = (f"G98 G83 X{inch4(x)} Y{inch4(y)} Z{inch4(z)} R{inch4(r)} "
                        f"Q0.1500 F8.0")
                first = False
            elif k == 0:
                text = f"X{inch4(x)} Y{inch4(y)}"
            else:
                text = f"X{inch4(x)}"
            p.drill(text, "G83", x, y, z, r)
    p.add("G80")
    p.add("G00 Z1.0000")
    p.add("M05")
    p.add("M30")
    p.add("%")
    return p


def main() -> None:
    root = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent.parent
    write_sample(root, "launch-container", "nc", launch_container(), eol="\r\n")
    write_sample(root, "fuselage-joint", "ngc", fuselage_joint())
    write_sample(root, "sinumerik-panel", "mpf", sinumerik_panel(), sidecar_units="mm")
    write_sample(root, "explicit-drill", "nc", explicit_drill(), sidecar_units="mm")
    write_sample(root, "incremental-repeat", "ngc", incremental_repeat(), sidecar_units="mm")
    write_sample(root, "inch-plate", "nc", inch_plate(), sidecar_units="inch")


if __name__ == "__main__":
    main()
