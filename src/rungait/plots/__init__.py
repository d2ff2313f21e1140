"""Figures. matplotlib is imported inside each function (Agg backend), never at package import."""
