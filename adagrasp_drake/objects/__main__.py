"""``python -m adagrasp_drake.objects DIRECTORY`` writes the catalog's model files there."""

import sys

from adagrasp_drake.objects.model_files import main

sys.exit(main())
