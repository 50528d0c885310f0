"""Entry point of the ``jaxblade`` command."""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from .. import __version__
from ..errors import DistributedError, InputError, UnstableSystemError
from .options import as_cli_error, check_given


class OneLineParser(argparse.ArgumentParser):
    """argparse with its errors on one line of stderr (exit 2), like an InputError's;
    subcommand parsers inherit the class."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {_one_line(message)}\n")


def _one_line(text) -> str:
    return " ".join(str(text).split("\n"))


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(
        prog="jaxblade",
        description="Random gust response of a flexible nonrotating rotor blade "
        "in a pulsating stream (Tang & Dowell 1995), in JAX.",
    )
    parser.add_argument("--version", action="version", version=f"jaxblade {__version__}")
    parser.add_argument("--no-cache", action="store_true",
                        help="do not use the persistent caches (also: JAXBLADE_NO_CACHE=1); by default "
                        "compiled programs are kept in $XDG_CACHE_HOME/jaxblade/xla (~/.cache/jaxblade/xla) and "
                        "the traced programs beside it in .../jaxblade/programs")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    from . import __path__ as cli_path

    for info in sorted(pkgutil.iter_modules(cli_path), key=lambda i: i.name):
        if info.name.startswith("cmd_"):
            importlib.import_module(f"{__package__}.{info.name}").register(sub)
    return parser


def given_options(parser: argparse.ArgumentParser, argv) -> set:
    """The dests of the options written on the command line (parsed once more with every
    default suppressed), so that they can override a --case file."""
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    saved = []
    for p in [parser, *sub.choices.values()]:
        for a in p._actions:
            saved.append((a, a.default))
            a.default = argparse.SUPPRESS
    try:
        ns = parser.parse_args(argv)
    finally:
        for a, d in saved:
            a.default = d
    return set(vars(ns))


def subparser(parser: argparse.ArgumentParser, command: str) -> argparse.ArgumentParser:
    """The parser of subcommand ``command``."""
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices[command]


def main(argv=None, start=None) -> int:
    """Parse ``argv`` (default sys.argv[1:]) and run the subcommand. ``start``, called
    after the arguments are parsed and before any work, sets JAX up (:func:`entry`):
    --help, --version and argument errors answer without importing JAX."""
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        args._given = given_options(parser, sys.argv[1:] if argv is None else argv)
    except KeyboardInterrupt:
        print("jaxblade: interrupted", file=sys.stderr)
        return 130
    try:
        if start is not None:
            start()
        from .checks import preflight

        if getattr(args, "case", None) and args.command != "run":
            # --case FILE: the file's [run] table under the typed options (`jaxblade run
            # CASE` reads its [run] table itself)
            from .common import apply_run_table, note_rotor_unused, note_run_only_tables, note_unused_run_keys

            note_unused_run_keys(args, apply_run_table(args, subparser(parser, args.command)))
            note_run_only_tables(args)
            note_rotor_unused(args)
        check_given(args, args._given, subparser(parser, args.command))  # options that do not apply: refused
        preflight(args)  # output paths, the checkpoint file, the resource estimate: before any work
        return int(args.func(args) or 0)
    except InputError as exc:
        # the API's names (n_bins, Flow.omega) as the flags this command has (--bins, --omega-hz)
        print(f"jaxblade: error: {_one_line(as_cli_error(exc, subparser(parser, args.command)))}", file=sys.stderr)
        return 2
    except UnstableSystemError as exc:
        print(f"jaxblade: unstable: {_one_line(exc)}", file=sys.stderr)
        return 3
    except DistributedError as exc:
        print(f"jaxblade: distributed: {_one_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("jaxblade: interrupted", file=sys.stderr)
        return 130


def use_every_core() -> int:
    """One JAX CPU device per core (the Monte Carlo spreads its lane batches over the
    devices: about 2x on 2 cores), unless JAX_NUM_CPU_DEVICES or XLA's
    --xla_force_host_platform_device_count already says otherwise. Only before JAX
    has started its backends; returns the device count asked for (0: left alone)."""
    import os

    import jax

    if "JAX_NUM_CPU_DEVICES" in os.environ or "force_host_platform_device_count" in os.environ.get("XLA_FLAGS", ""):
        return 0
    try:
        n = len(os.sched_getaffinity(0))
    except AttributeError:
        n = os.cpu_count() or 1
    try:
        jax.config.update("jax_num_cpu_devices", n)
    except Exception:  # noqa: BLE001 - the backends are up already: keep them
        return 0
    return n


#: Environment variable that turns the persistent compilation cache off (any value but "" or "0").
NO_CACHE_ENV = "JAXBLADE_NO_CACHE"
#: Largest size of the cache (bytes). A finite size also makes JAX evict least recently
#: used entries and take a file lock around every read and write, so that two
#: processes can share the directory.
CACHE_MAX_BYTES = 2 * 1024**3


def cache_dir() -> str:
    """Where the compiled programs are kept: $XDG_CACHE_HOME/jaxblade/xla (default
    ~/.cache/jaxblade/xla)."""
    import os

    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "jaxblade", "xla")


def program_dir() -> str:
    """Where the exported programs (the traced and lowered programs, :mod:`jaxblade.compiled`)
    and small host results are kept: $XDG_CACHE_HOME/jaxblade/programs (default
    ~/.cache/jaxblade/programs)."""
    import os

    return os.path.join(os.path.dirname(cache_dir()), "programs")


def use_compilation_cache(argv) -> str | None:
    """JAX's persistent compilation cache in :func:`cache_dir`, so that a second command
    loads the programs the first one compiled instead of compiling them again (most of
    a short command's time); and the program cache in :func:`program_dir`
    (:mod:`jaxblade.disk_cache`: a new process also skips the tracing and lowering). Both
    off with ``--no-cache`` or JAXBLADE_NO_CACHE=1; XLA's cache is left to
    JAX when JAX_COMPILATION_CACHE_DIR is set; skipped when the directory cannot be
    made or written. Returns the directory in use, or None."""
    import os

    import jax

    from .. import disk_cache

    if "--no-cache" in argv or os.environ.get(NO_CACHE_ENV, "") not in ("", "0"):
        disk_cache.use_program_cache(None)
        return None
    disk_cache.use_program_cache(program_dir())
    if os.environ.get("JAX_COMPILATION_CACHE_DIR"):
        return os.environ["JAX_COMPILATION_CACHE_DIR"]
    path = cache_dir()
    if not disk_cache.writable_dir(path):
        return None
    jax.config.update("jax_compilation_cache_dir", path)
    jax.config.update("jax_compilation_cache_max_size", CACHE_MAX_BYTES)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    return path


def start_jax() -> None:
    """Every core and the compilation cache (before JAX starts its backends)."""
    use_every_core()
    use_compilation_cache(sys.argv[1:])


def entry() -> int:
    """The ``jaxblade`` console script: :func:`main`, which calls :func:`start_jax` once
    the arguments are parsed."""
    return main(start=start_jax)


if __name__ == "__main__":
    sys.exit(entry())
