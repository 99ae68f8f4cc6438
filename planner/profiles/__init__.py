"""Velocity profiles along a path or a planned route with CasADi and Ipopt: the problem, the NLP, the solve with its dense verification, the result, and the time-energy Pareto front."""
