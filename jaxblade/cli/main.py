"""Entry point of the ``jaxblade`` command."""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from .. import __version__
from ..errors import InputError, UnstableSystemError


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
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    from . import __path__ as cli_path

    for info in sorted(pkgutil.iter_modules(cli_path), key=lambda i: i.name):
        if info.name.startswith("cmd_"):
            importlib.import_module(f"{__package__}.{info.name}").register(sub)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except InputError as exc:
        print(f"jaxblade: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except UnstableSystemError as exc:
        print(f"jaxblade: unstable: {_one_line(exc)}", file=sys.stderr)
        return 3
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


def entry() -> int:
    """The ``jaxblade`` console script: every core, then :func:`main`."""
    use_every_core()
    return main()


if __name__ == "__main__":
    sys.exit(entry())
