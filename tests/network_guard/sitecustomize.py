"""Imported at start-up by every Python process whose PYTHONPATH begins with this folder (the site
module does so): the outside network is refused there as in the tests (tests/outside_network.py)."""

import outside_network

outside_network.refuse()
