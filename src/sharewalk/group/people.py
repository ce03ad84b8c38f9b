"""The moving people of chapter 9, now :mod:`sharewalk.people` (the single-walker loop uses
them too): every name is re-exported here, so ``sharewalk.group.people`` keeps working."""

from ..people import *  # noqa: F403
from ..people import __all__  # noqa: F401
