"""The bake: gather/compute/write, checks, the segment plan and cache, shape keys, PC2,
the result object, cost estimate, worker-thread jobs."""
