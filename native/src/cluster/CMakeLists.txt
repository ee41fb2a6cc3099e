# Clustering of the slices: k-means, k-medoids, silhouettes and the sweep over k.
brdfmix_folder(cluster SOURCES cluster_sweep.cpp kmeans.cpp kmedoids.cpp silhouette.cpp
               DEPENDS base slices)
