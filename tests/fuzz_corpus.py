"""A fixed corpus of hostile inputs for the CLI and the case reader (issue 21):
argv lists for ``jaxblade`` and case-file texts. tests/cli/test_fuzz.py runs them and
checks the contract: exit 0 with finite results, 2 with one named line on stderr, or
3 with the Floquet multiplier -- never a traceback."""

_V = ["variance", "--method"]
_SMALL = ["--bins", "2", "--azimuth-bins", "8"]

#: argv lists whose answer is exit 0 (a small, sound computation)
OK = [
    ["modes"],
    ["modes", "--json", "--raw"],
    ["gust", "--duration", "1", "--bins", "4", "--json"],
    # 8 bins miss most of the Dryden band's variance: gone on only when asked (issue 29)
    ["gust", "--spectrum", "dryden", "--duration", "1", "--bins", "8", "--allow-unresolved"],
    _V + ["onera-exact", "--json"] + _SMALL,
    _V + ["classical-exact"] + _SMALL,
    _V + ["onera-exact", "--discrete", "--bins", "2", "--azimuth-bins", "20", "--json"],
    _V + ["onera-exact", "--omega-hz", "1"] + _SMALL,
]

#: argv lists whose answer is exit 3 (no stationary variance)
UNSTABLE = [
    _V + ["onera-exact", "--centroid", "aft"] + _SMALL,
    _V + ["classical-exact", "--u0", "60"] + _SMALL,
]

#: argv lists whose answer is exit 2 (refused, named)
BAD = [
    ["gust", "--spectrum", "dryden", "--duration", "1", "--bins", "8"],  # unresolved: the count needed is named
    [], ["nonsense"], ["modes", "--n-flap", "0"], ["modes", "--n-flap", "x"], ["modes", "--centroid", "up"],
    ["modes", "--n-torsion", "21"], ["modes", "--n-flap", "-3"],
    ["gust", "--realizations", "1000000000"], ["gust", "--duration", "1e7"], ["gust", "--bins", "1000000000"],
    ["gust", "--duration", "nan"], ["gust", "--duration", "-1"], ["gust", "--dt", "0"], ["gust", "--dt", "inf"],
    ["gust", "--seed", "-1"], ["gust", "--seed", "99999999999"], ["gust", "--realizations", "0"],
    ["gust", "--band-hz", "40", "0"], ["gust", "--band-hz", "nan", "1"], ["gust", "--band-hz", "0"],
    ["gust", "--spectrum", "dryden", "--sigma", "1e200"], ["gust", "--spectrum", "dryden", "--sigma", "-1"],
    ["gust", "--spectrum", "dryden", "--length-scale", "0"], ["gust", "--spectrum", "table"],
    ["gust", "--spectrum", "table", "--table", "/nonexistent/t.txt"], ["gust", "--spectrum", "table", "--table", "/"],
    ["gust", "--level", "1", "--spectrum", "dryden"], ["gust", "--level", "1e300"], ["gust", "--level", "-1"],
    ["gust", "--out", "/proc/self/x.csv"], ["gust", "--out", "/nonexistent/x.csv"], ["gust", "--out", "/"],
    ["gust", "--sweep-s", "1"], ["gust", "--spectrum", "sweep", "--realizations", "2"],
    ["gust", "--method", "magic"], ["gust", "--dt", "0.1"],
    ["lift", "--k-omega", "1e-12"], ["lift", "--k-omega", "0"], ["lift", "--k-omega", "nan"],
    ["lift", "--theta0-deg", "0"], ["lift", "--mu", "1"], ["lift", "--mu", "-0.1"], ["lift", "--n-steps", "2"],
    ["lift", "--u0", "0"], ["lift", "--model", "potential"], ["lift", "--lambda", "0"],
    _V + ["onera-exact", "--azimuth-bins", "100000"], _V + ["onera-exact", "--azimuth-bins", "2"],
    _V + ["onera-exact", "--n-elements", "200"], _V + ["onera-exact", "--n-elements", "0"],
    _V + ["onera-mc", "--duration", "1e7"], _V + ["onera-mc", "--realizations", "0"],
    _V + ["onera-mc", "--dt", "0.01"], _V + ["onera-mc", "--duration", "0.01"],
    _V + ["onera-mc", "--discrete"], _V + ["classical-tf", "--bins", "100000"],
    _V + ["classical-exact", "--u-eta-rms-ratio", "0.02"], _V + ["onera-exact", "--u-eta-rms-ratio", "0.9"],
    _V + ["onera-exact", "--mu", "1.5"], _V + ["onera-exact", "--mu", "nan"], _V + ["onera-exact", "--u0", "-5"],
    _V + ["onera-exact", "--omega-hz", "0"], _V + ["onera-exact", "--omega-hz", "inf"],
    _V + ["onera-exact", "--theta0-deg", "90"], _V + ["onera-exact", "--psd-deg2-hz", "-1"],
    _V + ["onera-exact", "--psd-deg2-hz", "1e308"], _V + ["onera-exact", "--bins", "0"],
    _V + ["onera-exact", "--bins", "4", "--bin-width-hz", "10"], _V + ["onera-exact", "--bin-width-hz", "7"],
    _V + ["onera-exact", "--checkpoint", "x.npz"], _V + ["onera-exact", "--chunk", "5"],
    _V + ["onera-exact", "--single-record"], _V + ["onera-exact", "--resume"],
    _V + ["onera-mc", "--checkpoint", "/"], _V + ["onera-mc", "--checkpoint", "/nonexistent/c.npz"],
    _V + ["onera-mc", "--checkpoint", "/proc/self/c.npz"], _V + ["onera-mc", "--seed", "-4"],
    _V + ["onera-mc", "--chunk", "0"], _V + ["euler"], _V + ["onera-exact", "--n-flap", "25"],
    ["flutter", "--model", "euler"], ["flutter", "--u-max", "0.1"], ["flutter", "--grid", "2"],
    ["flutter", "--u-min", "nan"], ["flutter", "--lambda", "-1"],
    ["sensitivity", "--method", "onera-mc"], ["sensitivity", "--bins", "0"], ["sensitivity", "--top", "x"],
    ["fit-onera", "--target", "nothing"], ["fit-onera", "--fit", "gamma"], ["fit-onera", "--max-iter", "0"],
    ["fit-onera", "--plot", "/proc/self/p.png"], ["fit-onera", "--mu", "abc"],
    ["paper", "--only", "fig99"], ["paper", "--out", "/proc/x"],
    ["run", "/nonexistent/case.toml"], ["run", "/"], ["run", "/bin/ls"],
    # issue 21's remaining examples: sizes past any machine's memory or the work budget
    # (named: the band, the modes, the period), levels that overflow, options now used
    _V + ["onera-exact", "--band-hz", "0", "1e6"], _V + ["classical-exact", "--band-hz", "0", "1e6"],
    _V + ["onera-exact", "--n-flap", "20", "--n-torsion", "20"],
    _V + ["classical-exact", "--n-flap", "20", "--n-torsion", "20"],
    _V + ["onera-exact", "--omega-hz", "0.0001"],
    _V + ["onera-exact", "--spectrum", "table", "--table", "psd308.txt"],
    ["gust", "--spectrum", "table", "--table", "psd308.txt"], ["gust", "--spectrum", "table", "--table", "psdnan.txt"],
    _V + ["classical-exact", "--spectrum", "dryden", "--sigma", "1e200", "--length-scale", "10"],
    ["gust", "--spectrum", "von-karman", "--sigma", "1e60", "--length-scale", "10"],
    _V + ["onera-exact", "--discrete", "--azimuth-bins", "30"], _V + ["onera-exact", "--discrete", "--azimuth-bins", "200"],
    _V + ["onera-mc", "--realizations", "10000000"], _V + ["onera-superposed", "--duration", "1e7"],
    _V + ["onera-mc", "--single-record", "--duration", "1e7"],
]

# issue 32: options of another method or mode (the table of cli/options.py; tests/test_fuzz.py
# also generates one case per rule), output paths onto special files, special and huge input files
BAD += [
    _V + ["classical-exact", "--realizations", "100"], _V + ["classical-exact", "--duration", "5"],
    _V + ["onera-exact", "--seed", "3"], _V + ["classical-tf", "--lambda", "0.3"],
    _V + ["classical-exact", "--apparent-mass-at", "midchord"], _V + ["onera-exact", "--gust-force", "u2"],
    _V + ["onera-exact", "--spectrum", "dryden", "--psd-deg2-hz", "0.01"], _V + ["onera-exact", "--sigma", "2"],
    _V + ["onera-mc", "--overwrite"], ["gust", "--airspeed", "30"], ["flutter", "--model", "classical", "--lambda", "1"],
    _V + ["onera-exact", "--csv", "/dev/null"], _V + ["onera-exact", "--csv", "."], _V + ["onera-exact", "--csv", ""],
    _V + ["onera-exact", "--csv", "/proc/self/v.csv"], _V + ["onera-exact", "--csv", "v.txt"],
    _V + ["onera-exact", "--csv", "pipe"], ["gust", "--out", "pipe"], ["gust", "--out", "/dev/stdout"],
    ["fan", "--out", "fan.xyz"], ["fan", "--out", "/dev/null"], ["fit-onera", "--plot", "pipe"],
    ["fit-onera", "--plot", "fit.bmpx"], _V + ["onera-mc", "--checkpoint", "/dev/null", "--overwrite"],
    _V + ["onera-mc", "--checkpoint", "pipe", "--resume"],
    _V + ["onera-exact", "--case", "pipe"], _V + ["onera-exact", "--case", "/dev/zero"],
    _V + ["onera-exact", "--case", "deep.toml"], ["modes", "--case", "/dev/null"],
    _V + ["onera-exact", "--spectrum", "table", "--table", "pipe"],
    _V + ["onera-exact", "--spectrum", "table", "--table", "rows.txt"],
    ["gust", "--spectrum", "table", "--table", "rows.txt"],
]

#: files the argv lists name (written in the test's working directory); "pipe" is a FIFO
#: made there (nothing may open it: it would hang)
FILES = {"psd308.txt": "# f_hz G\n0 1e-3\n100 1e308\n", "psdnan.txt": "0 1\n100 nan\n",
         "deep.toml": "a = " + "[" * 5000 + "]" * 5000 + "\n",
         "rows.txt": "".join(f"{i * 1e-3:.6g} 1e-4\n" for i in range(200_001))}
FIFOS = ["pipe"]

#: argv lists run as real subprocesses (the entry point, its imports, its exit code);
#: a refused mode count as a real process: tests/cli/test_cmd_modes.py
SUBPROCESS = [
    (["--version"], 0),
    (["gust", "--realizations", "1000000000"], 2),
]

_FIG = '[figure]\nnumber = 1\nkind = "variance"\n'

#: case-file texts: each is read (load_case) and built (to_case): a Case, or a
#: CaseFileError/InputError naming a key
CASES = [
    _FIG,
    _FIG + "[flow]\nk_omega = 0.3\n",
    _FIG + "[flow]\nmu = 0.3\ntheta0_deg = 3\n",
    _FIG + '[sweep]\nparameter = "k_omega"\nvalues = [0.2, 0.4]\n',
    _FIG + '[run]\nmethods = ["onera-exact", "onera-mc"]\nrealizations = 64\n',
    _FIG + "[gust]\nbins = 8\nband_hz = [0.0, 20.0]\n",
    "",
    "[figure]\n",
    '[figure]\nkind = "nothing"\n',
    _FIG + "[flow]\nmu = true\n",
    _FIG + '[flow]\nmu = "0.1"\n',
    _FIG + "[flow]\nmu = 1.5\n",
    _FIG + "[flow]\nu0_m_s = -1\n",
    _FIG + "[flow]\nu0_m_s = nan\n",
    _FIG + "[flow]\nu0_m_s = inf\n",
    _FIG + "[flow]\nomega_hz = 8\nk_omega = 0.3\n",
    _FIG + "[flow]\nspeed = 3\n",
    _FIG + "[wind]\nu = 3\n",
    _FIG + "flow = 3\n",
    _FIG + "[blade]\nn_flap = 0\n",
    _FIG + "[blade]\nn_flap = 2.5\n",
    _FIG + '[blade]\ncentroid = "up"\n',
    _FIG + "[blade]\nraw = 1\n",
    _FIG + "[gust]\nband_hz = [40.0, 0.0]\n",
    _FIG + "[gust]\nband_hz = [0.0]\n",
    _FIG + "[gust]\nbins = 0\n",
    _FIG + "[gust]\npsd_deg2_hz = -1\n",
    _FIG + "[gust]\nu_eta_rms_ratio = 0.9\n",
    _FIG + '[run]\nmethods = ["euler"]\n',
    _FIG + "[run]\nmethods = []\n",
    _FIG + "[run]\nrealizations = 0\n",
    _FIG + "[run]\ndt_s = 0\n",
    _FIG + "[run]\nduration_s = 1e9\n",
    _FIG + "[run]\nseed = -1\n",
    _FIG + '[sweep]\nparameter = "colour"\nvalues = [1.0]\n',
    _FIG + '[sweep]\nparameter = "mu"\n',
    _FIG + '[sweep]\nparameter = "mu"\nvalues = []\n',
    _FIG + '[sweep]\nparameter = "mu"\nvalues = ["a"]\n',
    _FIG + "[lift]\nk_min = 1.0\nk_max = 0.5\n",
    _FIG + "[quick]\nsweep_values = [0.1]\n",
    "[figure\nkind = 3",
    "\x00\x01\x02binary",
    "[figure]\nkind = 'variance'\n[flow]\nmu = 0.1\nmu = 0.2\n",
    # issue 32: nesting past the reader's limit (RecursionError must not escape)
    "x = " + "[" * 2000 + "]" * 2000 + "\n",
    "x = " + "{a = " * 2000 + "1" + "}" * 2000 + "\n",
    _FIG + "[blade]\nn_flap = " + "[" * 40 + "1" + "]" * 40 + "\n",
]
