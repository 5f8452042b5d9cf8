"""Layered reflective shadow maps with a cone-traced gather (Zhang et al.): registry name ``lrsm``.

See ``renderers/lrsm/README.md`` for the algorithm and every choice where the paper is vague.
"""
