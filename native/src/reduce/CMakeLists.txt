# Dimensionality reduction of the slices (classical MDS, Isomap, LLE, PCA over a k-NN graph), its
# error measures and the sweep over its parameters.
brdfmix_folder(reduce SOURCES classical_mds.cpp isomap.cpp knn_graph.cpp lle.cpp pca.cpp reduction_error.cpp
               reduction_sweep.cpp
               DEPENDS base slices)
