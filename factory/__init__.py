"""dexfactory: a dataset factory for dexterous robot hands."""

__version__ = "0.1.0"
