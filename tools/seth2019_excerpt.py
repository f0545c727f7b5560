"""Cut tests/data/seth2019_excerpt/ from ../shared/data/seth2019 (Seth et al. 2019, CC BY 4.0):
one second of the unloaded abduction ABD02, markers (frames FIRST..FIRST+99 at 100 Hz) and the
EMG samples of the same second (1000 Hz), and one second of the unloaded shrug SHRUG02's markers
(the shoulders held up), times rebased to 0. Run from the repository root:
    python tools/seth2019_excerpt.py ../shared/data/seth2019 tests/data/seth2019_excerpt
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

TRIAL = "ABD02"
FIRST = 180
"""First marker frame of the excerpt: humerothoracic elevation rises from about 50 to 130 deg."""
SHRUG, SHRUG_FIRST = "SHRUG02", 110
"""The shrug's second: frames 110-209, the shoulders raised and held (issue 24: on main 8300688
SLS could not solve frames 122-209 of the trial)."""
FRAMES = 100
EMG_PER_FRAME = 10
TRC_HEADER = 5
EMG_HEADER = 9  # 7 header lines, a blank line, the `Frame #` row


def cut_trc(source: Path, target: Path, first: int = FIRST) -> None:
    lines = source.read_text().splitlines()
    header = lines[:TRC_HEADER]
    keys, values = header[1].split("\t"), header[2].split("\t")
    for key in ("NumFrames", "OrigNumFrames"):
        values[keys.index(key)] = str(FRAMES)
    header[2] = "\t".join(values)

    rows = []
    for k, line in enumerate(lines[TRC_HEADER + first:TRC_HEADER + first + FRAMES]):
        fields = line.split("\t")
        fields[0], fields[1] = str(k), f"{k / 100:g}"
        rows.append("\t".join(fields))
    target.write_text("\n".join([*header, *rows]) + "\n")


def cut_emg(source: Path, target: Path) -> None:
    lines = source.read_text().splitlines()
    header = lines[:EMG_HEADER]
    header[4] = header[4].replace(header[4].split("\t")[0], f"{FRAMES / 100:.3f}")
    first = FIRST * EMG_PER_FRAME
    rows = []
    for k, line in enumerate(lines[EMG_HEADER + first:EMG_HEADER + first
                                   + FRAMES * EMG_PER_FRAME]):
        fields = line.split("\t")
        fields[0] = str(k)
        rows.append("\t".join(fields))
    target.write_text("\r\n".join([*header, *rows]) + "\r\n" if "\r" in source.read_text()
                      else "\n".join([*header, *rows]) + "\n")


def main(data: str, out: str) -> None:
    data_dir, out_dir = Path(data), Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    cut_trc(data_dir / "markers" / f"{TRIAL}.trc", out_dir / f"{TRIAL}_excerpt.trc")
    cut_emg(data_dir / "emg" / f"{TRIAL.lower()}.exp", out_dir / f"{TRIAL.lower()}_excerpt.exp")
    cut_trc(data_dir / "markers" / f"{SHRUG}.trc", out_dir / f"{SHRUG}_excerpt.trc", SHRUG_FIRST)
    shutil.copy(data_dir / "LICENSE_data.txt", out_dir / "LICENSE_data.txt")


if __name__ == "__main__":
    main(*sys.argv[1:3])
