"""The co-simulation engines that run an SSP file from the file alone (``python -m cosim ssp --engine``)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class SspEngine:
    """One engine: what it is (``description``, for the help) and the module whose ``run_ssp`` runs a file."""

    description: str
    module: str

    def run_ssp(self, path, identifiers=None, stop=None):
        """Run the SSP file ``path`` in this engine (see the module's ``run_ssp``)."""
        import importlib

        return importlib.import_module(self.module).run_ssp(path, identifiers=identifiers, stop=stop)


#: Every engine by its name; the first is the default.
SSP_ENGINES = {
    "ecos": SspEngine("Ecos (ecospy), FMI 3.0 and 2.0", "cosim.exchange.ecos"),
    "libcosim": SspEngine("libcosim (libcosimpy, the Open Simulation Platform's), FMI 2.0 only: "
                          "fmus/fmi2/HexapodLegStroke.ssp", "cosim.exchange.libcosim"),
}
