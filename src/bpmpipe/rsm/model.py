"""A fitted response surface as a self-contained predictor and its model file.

:class:`ResponseSurface` holds everything needed to predict a response and its
prediction interval at new coded settings without the data it was fitted to: terms,
coefficients, their covariance matrix, the residual variance and degrees of freedom,
and the response transform.  :meth:`ResponseSurface.to_dict` gives a JSON-serialisable
dict (the model file) and :meth:`ResponseSurface.from_dict` rebuilds the predictor.
"""

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy import stats

from bpmpipe.data.jsonable import plain
from bpmpipe.errors import InputError
from bpmpipe.rsm.terms import MAX_DEGREE, model_matrix, term_label
from bpmpipe.rsm.transform import Transform

#: value of the ``format`` key of a model file
MODEL_FORMAT = "bpmpipe.rsm.response_surface"

#: version of the model-file layout
MODEL_VERSION = 1

#: default coverage of prediction intervals
DEFAULT_LEVEL = 0.95


@dataclass(frozen=True, eq=False)
class ResponseSurface:
    """Second-order response surface in coded factors.

    Attributes
    ----------
    response : str
        Name of the response (e.g. ``"ucs"``).
    factors : tuple[str, ...]
        Factor names, in the order of the coded columns.
    terms : tuple[tuple[int, ...], ...]
        Model terms as sorted factor-index tuples (:mod:`bpmpipe.rsm.terms`).
    coefficients : numpy.ndarray, shape (p,)
        OLS estimates on the transformed scale, one per term.
    covariance : numpy.ndarray, shape (p, p)
        Estimated covariance of the coefficients, s**2 (X'X)**-1.
    residual_variance : float
        s**2, the residual mean square.
    residual_df : int
        Residual degrees of freedom n - p.
    transform : Transform
        Response transform the model was fitted on.
    factor_ranges : dict[str, tuple[float, float]] or None
        Natural values at coded -1 and +1 of each factor, if known.
    statistics : dict
        Fit statistics carried along for reports (see
        :func:`bpmpipe.rsm.fit.fit_response_surface`); not used to predict.
    """

    response: str
    factors: tuple
    terms: tuple
    coefficients: np.ndarray
    covariance: np.ndarray
    residual_variance: float
    residual_df: int
    transform: Transform = field(default_factory=Transform)
    factor_ranges: dict | None = None
    statistics: dict = field(default_factory=dict)

    @property
    def term_labels(self):
        """Readable term labels, in term order."""
        return [term_label(term, self.factors) for term in self.terms]

    def coded_array(self, coded):
        """Coded settings as an (n, k) array in factor order.

        Parameters
        ----------
        coded : pandas.DataFrame or array_like
            A DataFrame with one column per factor name (any order, extra columns
            ignored), or an array whose columns are in :attr:`factors` order.
        """
        if isinstance(coded, pd.DataFrame):
            missing = [name for name in self.factors if name not in coded.columns]
            if missing:
                raise InputError("coded", list(coded.columns), "columns " + ", ".join(missing))
            return coded[list(self.factors)].to_numpy(dtype=float)
        array = np.atleast_2d(np.asarray(coded, dtype=float))
        if array.ndim != 2 or array.shape[1] != len(self.factors):
            raise InputError("coded", f"shape {array.shape}",
                             f"an array with {len(self.factors)} columns")
        return array

    def linear_predictor(self, coded):
        """Predicted mean on the transformed scale, x' b."""
        rows = model_matrix(self.coded_array(coded), self.terms)
        return np.einsum("ij,j->i", rows, self.coefficients)

    def mean(self, coded):
        """Point prediction on the natural response scale, as a numpy array.

        With a log or Box-Cox transform this is g^-1(x' b), which estimates the
        median (not the mean) of the response when the errors are symmetric on the
        transformed scale.
        """
        return self.transform.inverse(self.linear_predictor(coded))

    def predict(self, coded, level=DEFAULT_LEVEL):
        """Point prediction and prediction interval for a new observation.

        Prediction interval on the transformed scale (Montgomery, Peck & Vining,
        *Introduction to Linear Regression Analysis*, 5th ed., 2012, section 3.5):

            x0' b  +/-  t(1 - (1 - level)/2, n - p) * sqrt(s**2 + x0' C x0),

        C the coefficient covariance s**2 (X'X)**-1; both ends and the point prediction
        are back-transformed with g^-1, which keeps the coverage because g is monotone.

        Parameters
        ----------
        coded : pandas.DataFrame or array_like
            Coded settings (see :meth:`coded_array`).
        level : float
            Coverage of the interval, in (0, 1).

        Returns
        -------
        pandas.DataFrame
            Columns ``mean``, ``pi_lower``, ``pi_upper`` (natural response scale);
            the index of ``coded`` if it is a DataFrame.
        """
        if not (isinstance(level, float | int) and 0.0 < level < 1.0):
            raise InputError("level", level, "a number in (0, 1)")
        rows = model_matrix(self.coded_array(coded), self.terms)
        centre = np.einsum("ij,j->i", rows, self.coefficients)
        variance = self.residual_variance + np.einsum(
            "ij,jk,ik->i", rows, self.covariance, rows
        )
        half_width = stats.t.ppf(0.5 + 0.5 * level, self.residual_df) * np.sqrt(variance)
        index = coded.index if isinstance(coded, pd.DataFrame) else None
        return pd.DataFrame(
            {
                "mean": self.transform.inverse(centre),
                "pi_lower": self.transform.inverse(centre - half_width),
                "pi_upper": self.transform.inverse(centre + half_width),
            },
            index=index,
        )

    def to_dict(self):
        """JSON-serialisable model file.

        Returns
        -------
        dict
            Keys: ``format``, ``version``, ``response``, ``factors`` (list of names),
            ``factor_ranges`` ({name: [low, high]} or None), ``terms`` (each a list
            of factor names: [] intercept, [a] main, [a, b] interaction, [a, a]
            square), ``coefficients``, ``covariance`` (list of rows),
            ``residual_variance``, ``residual_df``, ``transform`` ({"name",
            "lambda"}), ``statistics`` (NaN written as None).
        """
        ranges = None
        if self.factor_ranges is not None:
            ranges = {name: [float(lo), float(hi)] for name, (lo, hi) in
                      self.factor_ranges.items()}
        return {
            "format": MODEL_FORMAT,
            "version": MODEL_VERSION,
            "response": self.response,
            "factors": list(self.factors),
            "factor_ranges": ranges,
            "terms": [[self.factors[i] for i in term] for term in self.terms],
            "coefficients": [float(b) for b in self.coefficients],
            "covariance": [[float(c) for c in row] for row in self.covariance],
            "residual_variance": float(self.residual_variance),
            "residual_df": int(self.residual_df),
            "transform": self.transform.to_dict(),
            "statistics": plain(self.statistics),
        }

    @classmethod
    def from_dict(cls, data):
        """Rebuild a :class:`ResponseSurface` from :meth:`to_dict` output.

        Raises
        ------
        InputError
            Naming the key (``model.<key>``) that is missing or inconsistent.
        """
        if not isinstance(data, dict) or data.get("format") != MODEL_FORMAT:
            found = data.get("format") if isinstance(data, dict) else type(data).__name__
            raise InputError("model.format", found, repr(MODEL_FORMAT))
        if data.get("version") != MODEL_VERSION:
            raise InputError("model.version", data.get("version"), str(MODEL_VERSION))
        missing = [key for key in _REQUIRED_KEYS if key not in data]
        if missing:
            raise InputError("model", sorted(data), "the keys " + ", ".join(missing))
        factors = tuple(data["factors"])
        index = {name: i for i, name in enumerate(factors)}
        terms = []
        for names in data["terms"]:
            if len(names) > MAX_DEGREE or any(name not in index for name in names):
                raise InputError("model.terms", names,
                                 f"at most {MAX_DEGREE} names from model.factors")
            terms.append(tuple(sorted(index[name] for name in names)))
        coefficients = np.asarray(data["coefficients"], dtype=float)
        covariance = np.asarray(data["covariance"], dtype=float)
        n_terms = len(terms)
        if coefficients.shape != (n_terms,):
            raise InputError("model.coefficients", f"{coefficients.size} values",
                             f"{n_terms} values, one per term")
        if covariance.shape != (n_terms, n_terms):
            raise InputError("model.covariance", f"shape {covariance.shape}",
                             f"a {n_terms} x {n_terms} matrix")
        residual_df = data["residual_df"]
        if not isinstance(residual_df, int) or residual_df < 1:
            raise InputError("model.residual_df", residual_df, "a whole number >= 1")
        variance = data["residual_variance"]
        if not (isinstance(variance, float | int) and math.isfinite(variance) and variance >= 0):
            raise InputError("model.residual_variance", variance, "a finite number >= 0")
        ranges = data["factor_ranges"]
        if ranges is not None:
            if not isinstance(ranges, dict) or set(ranges) != set(factors):
                raise InputError("model.factor_ranges", ranges,
                                 "null or a [low, high] pair for every factor")
            ranges = {name: (float(ranges[name][0]), float(ranges[name][1]))
                      for name in factors}
        statistics = {key: math.nan if value is None else value
                      for key, value in data.get("statistics", {}).items()}
        return cls(
            response=data["response"],
            factors=factors,
            terms=tuple(terms),
            coefficients=coefficients,
            covariance=covariance,
            residual_variance=float(variance),
            residual_df=residual_df,
            transform=Transform.from_dict(data["transform"]),
            factor_ranges=ranges,
            statistics=statistics,
        )


#: keys a model file must have besides ``format`` and ``version``
_REQUIRED_KEYS = (
    "response", "factors", "factor_ranges", "terms", "coefficients", "covariance",
    "residual_variance", "residual_df", "transform",
)


def as_surface(model):
    """A :class:`ResponseSurface` from itself or from its dict form."""
    return model if isinstance(model, ResponseSurface) else ResponseSurface.from_dict(model)
