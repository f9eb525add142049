"""A toy surrogate kind for the plug-in tests: a plane fitted by least squares, one module's worth.

Registered in ``surrogate.KINDS`` by the tests that use it (``monkeypatch.setitem``), never
by import: the built-in kinds stay the only ones outside a test.
"""

from __future__ import annotations

import numpy as np

from surrogate._info import created_stamp, info_from_document
from surrogate.base import KindSpec, Surrogate


class PlaneSurrogate(Surrogate):
    """y = b0 + sum_i b_i u_i in coded units u (least squares); no std, no interval."""

    kind = "plane"
    supports = {"std": False, "interval": False, "closed_form": False}

    def __init__(self, info, beta, **kw):
        super().__init__(info, **kw)
        self.beta = np.asarray(beta, float)
        self.stats = {"n": None}

    def _predict(self, coded):
        arrays = np.broadcast_arrays(*coded)
        return self.beta[0] + sum(b * a for b, a in zip(self.beta[1:], arrays))

    def _summary(self) -> str:
        return f"plane of {self.response}: {self.beta.tolist()}\n"

    def _document(self) -> dict:
        doc = self._plain_doc("coded = (x - centre) / half range")
        doc["model"] = {"beta": self.beta.tolist()}
        doc["statistics"] = self.stats
        doc.update(self._trailer())
        return doc

    @classmethod
    def _from_document(cls, doc):
        rs = cls(info_from_document(doc), doc["model"]["beta"])
        rs.stats = dict(doc.get("statistics") or {})
        return rs


def _fit_plane(td, *, study_hash=None, question=None):
    X = np.column_stack([np.ones(len(td.y)), td.coded])
    beta, *_ = np.linalg.lstsq(X, td.y, rcond=None)
    rs = PlaneSurrogate(td.info(created=created_stamp(), study_hash=study_hash, question=question), beta)
    rs.stats = {"n": int(len(td.y)), "n_dropped": int(td.n_dropped)}
    return rs


#: what a test registers: ``monkeypatch.setitem(KINDS, "plane", PLANE_KIND)``
PLANE_KIND = KindSpec(PlaneSurrogate, _fit_plane, {})
