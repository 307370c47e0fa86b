"""The interactive design explorer: a local web app (Starlette on uvicorn, Plotly.js served
from the installed ``plotly`` package) over :func:`waveabsorb.simulate.explore.explore_update`."""
