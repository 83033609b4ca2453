# benchmarks: added with the registration issue
