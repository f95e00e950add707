"""ChauffeurNet on highway-env. Importing the package registers the ``chauffeurnet/`` envs."""

import chauffeurnet.sim  # noqa: F401  (registers the Gymnasium scenarios)
