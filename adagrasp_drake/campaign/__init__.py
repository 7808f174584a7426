"""Success-rate campaigns: the plan of trials, the results store, running trials in processes of
their own (locally or on Dask), the report and replays. May import every layer below it."""
