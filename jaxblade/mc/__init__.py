"""Monte Carlo variance of the ONERA blade (docs/model.md section 9).

    table       the gust table: Shinozuka records on their period by one inverse FFT
    kernel      the plan (a pytree of a run's constants) and the init/step pair that
                adds lane batches of realizations to the sums
    sums        Accumulator: ensemble mean, variance and its standard error
    sharding    lane batches spread over devices, the same bits on any count
    checkpoint  atomic checkpoints with a run fingerprint
    driver      onera_mc_variance (method "onera-mc"): the loop, checkpoints, progress
    superposed  superposed_variance (method "onera-superposed"): the same estimate
                from 2M + 1 deterministic runs, batch-means standard error
"""
