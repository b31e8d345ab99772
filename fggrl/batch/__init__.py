"""Studies: many episodes of any machine on the compiled interpreter (fggrl.kernel), locally or on Dask."""
