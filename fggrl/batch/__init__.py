"""Studies: many episodes of any machine on the compiled interpreter (fggrl.kernel), locally or on Dask."""

ENGINES = ("compiled", "runtime")  # what runs a study's machines: the interpreter (fggrl.kernel), the runtime
