# conda env create -f environment.yml && conda activate lart_mini
# conda-forge only; the package itself installs through pip (editable).
name: lart_mini
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python=3.11
  - pip
  - pytorch=2.13.0=cpu_*   # the CPU build; drop "=cpu_*" on a CUDA machine
  - numpy>=1.26
  - scipy>=1.11
  - trimesh>=4.0
  - rtree>=1.0
  - scikit-image>=0.22
  - fast-simplification>=0.1.7
  - matplotlib>=3.8
  - tqdm>=4.66
  - jupyterlab>=4.2
  - ipywidgets>=8.1
  - pythreejs>=2.4
  - pytest>=8
  - hypothesis>=6.100
  - nbval>=0.11
  - pip:
      - -e .[dev]
