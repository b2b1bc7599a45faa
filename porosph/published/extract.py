"""Regenerate runs.csv from the paper's LaTeX source (provenance of the committed file).

    python porosph/published/extract.py ../shared/paper/000_0e41563ce5eaeb88.txt

Each row of the three simulation tables becomes one CSV row.  Bold rows are the paper's
"roughly neutral" runs, italic rows the run taken from Geretshauser et al. (2011, the
four-population paper).  Rows repeated across tables stay in each table."""
import csv
import re
import sys
from pathlib import Path

TABLES = {
    "tab:sim_mass": ["projectile_size"] * 3,
    "tab:sim_mass_ratio": ["target_size", "constant_ratio"],
    "tab:sim_porosity": ["porosity"] * 3,
}


def rows(tex: str):
    for m in re.finditer(r"\\begin\{table\*\}(.*?)\\end\{table\*\}", tex, re.S):
        body = m.group(1)
        lab = re.search(r"\\label\{(tab:[^}]+)\}", body)
        if not lab or lab.group(1) not in TABLES:
            continue
        names = TABLES[lab.group(1)]
        tab = body.split(r"\hline", 3)[-1]  # after the header rules
        panels = [p for p in re.split(r"\\hline", tab) if "&" in p]
        for k, panel in enumerate(panels):
            for line in panel.split(r"\\"):
                if line.count("&") != 5:
                    continue
                neutral = r"{\bf" in line
                four = r"\emph" in line
                clean = re.sub(r"\{\\bf\s*([^}]*)\}", r"\1", line)
                clean = re.sub(r"\\emph\{([^}]*)\}", r"\1", clean)
                cells = [c.strip().replace(r"\%", "%") for c in clean.split("&")]
                name, phi, rt, rp, v, growth = cells
                yield dict(table=names[k] if k < len(names) else names[-1], panel=k + 1,
                           name=name.replace(" (Reference)", "").strip(),
                           reference="Reference" in name,
                           phi=float(phi.rstrip("%")) / 100, R_t_cm=float(rt),
                           R_p_cm=float(rp), v_ms=float(v), growth=growth.strip(),
                           neutral=neutral, four_population=four)


def main(src, out=Path(__file__).with_name("runs.csv")):
    data = list(rows(Path(src).read_text()))
    with open(out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(data[0]))
        w.writeheader()
        w.writerows(data)
    distinct = {(r["phi"], r["R_t_cm"], r["R_p_cm"], r["v_ms"]) for r in data}
    print(f"{len(data)} rows, {len(distinct)} distinct runs -> {out}")


if __name__ == "__main__":
    main(sys.argv[1])
