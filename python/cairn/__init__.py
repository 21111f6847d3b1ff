"""Cairn from Python: readers and writers, aggregates, bound hierarchies, the catalogue of
`cairn analyze`, the Holsapple shape formulas over numpy arrays, runs of scenes, and
live REBOUND simulations.

Everything is computed by Cairn's C++ libraries (the extension ``cairn._cairn``); this
package only converts. Units are SI and are in every name (``mass_kg``, ``position_m``).
numpy array arguments must be float64 with the documented shape, else ValueError.

    import cairn
    snap = cairn.read("runs/small/snap_000100.h5")        # any format `cairn convert` reads
    agg = cairn.aggregates(snap)                          # union-find over touching spheres
    cat = cairn.analyze(snap)                             # the catalogue of `cairn analyze`
    cat.aggregates["beta"], cat.frames()["systems"]       # column arrays / pandas DataFrames
    cairn.shapes.phi_min(beta, gamma, omega)              # vectorised over numpy arrays
"""

from . import _cairn
from ._cairn import (
    AU_m,
    CATALOGUE_TABLES,
    Error,
    FileError,
    G_SI,
    M_sun_kg,
    Scene,
    SceneError,
    Snapshot,
    contact_pairs,
    count_snapshots,
    hierarchy,
    list_snapshots,
    read,
    read_all,
    resume,
    run,
    write,
)
from . import shapes
from ._catalogue import Catalogue, analyze
from ._rebound import from_rebound

__version__ = _cairn.__version__
version_line = _cairn.version_line

__all__ = [
    "AU_m", "CATALOGUE_TABLES", "Catalogue", "Error", "FileError", "G_SI", "M_sun_kg", "Scene",
    "SceneError", "Snapshot", "aggregates", "analyze", "contact_pairs", "count_snapshots",
    "from_rebound", "hierarchy", "list_snapshots", "read", "read_all", "resume", "run", "shapes",
    "write", "__version__",
]


def aggregates(position_m, radius_m=None, mass_kg=None, id=None, *, contact_tolerance=1.0e-2,
               min_particles=10, pairs=None):
    """Aggregates: connected components of the contact graph (spheres touching within
    |x_i - x_j| <= (r_i + r_j)(1 + contact_tolerance)), numbered 0, 1, ... by decreasing
    mass, then particle count, then smallest particle id.

    aggregates(snapshot, ...) uses the snapshot's arrays (and its contact sidecar, if any);
    aggregates(position_m (N, 3), radius_m (N,), mass_kg=None, id=None, ...) takes arrays
    (without masses every particle weighs 1, so the order is by particle count and the
    returned 'mass_kg' is None). pairs: (M, 2) contact index pairs to use instead of the
    geometric search.

    Returns a dict: 'aggregate_of' (N,) aggregate per particle, 'n_particles' and
    'mass_kg' per aggregate, 'members' (list of index arrays, by increasing particle id),
    'n_planetesimals' (aggregates with >= min_particles members).
    """
    if isinstance(position_m, Snapshot):
        snap = position_m
        if radius_m is not None or mass_kg is not None or id is not None:
            raise ValueError("aggregates(snapshot): give either a Snapshot or arrays, not both")
        if pairs is None and snap.contact_pairs is not None:
            pairs = snap.contact_pairs
        return _cairn._aggregates(snap.position_m, snap.radius_m, snap.mass_kg, snap.id,
                                  contact_tolerance, min_particles, pairs)
    if radius_m is None:
        raise ValueError("aggregates: radius_m is required with a position array")
    return _cairn._aggregates(position_m, radius_m, mass_kg, id, contact_tolerance, min_particles, pairs)
