# The authors' stance law (controller/stance.py: authors_stance): PD on the trunk, b_d = [m (a - g); R I R^T alpha].
stance_law: authors
