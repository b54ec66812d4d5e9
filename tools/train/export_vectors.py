"""Writes the test vectors of a model: export_vectors.py MODEL.json OUT.vectors.json"""
import sys

import export

export.write_vectors(sys.argv[1], sys.argv[2])
